"""
The model in ten lines
======================

Load the builtin robot, put it on a 30° slope and evaluate the terms of the integrated dynamic model at one
pose: the mass matrix M, the gravity vector G (eq. 7) and the Jacobian J (eq. 5) of Liu & Li.
"""

import matplotlib.pyplot as plt
import numpy as np

import momaslope

robot = momaslope.load_robot("pioneer3dx-powercube4")
model = momaslope.SlopeModel(robot, slope_deg=30.0)

zeta = np.array([0, 0, 0.2, 0, 0, 0.1, 0.6, 0.9, 0.0])  # ζ = [x_m, y_m, φ_m, φ_L, φ_R, q_1..q_4]
M = model.mass_matrix(zeta)                                # (n+5) × (n+5)
G = model.gravity(zeta)                                    # (n+5,)
J = model.jacobian(zeta)                                   # 6 × (n+2): ∂x/∂ζ · S̄
x = model.pose(zeta)                                       # [p_x, p_y, p_z, φ, θ, ψ] in frame B

print("end-effector pose x:", np.round(x, 4))
print("M symmetric:", np.allclose(M, M.T), " smallest eigenvalue:", np.linalg.eigvalsh(M).min())
print("cond(J):", np.linalg.cond(J))

# %%
# The three terms side by side. G's platform entries carry the slope: on 30° gravity pulls the platform
# downhill along −X_S, and the arm joints carry their own gravity torques.

names = ["x_m", "y_m", "φ_m", "φ_L", "φ_R", "q1", "q2", "q3", "q4"]
fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), layout="constrained")
image = axes[0].imshow(M, cmap="RdBu_r", vmin=-abs(M).max(), vmax=abs(M).max())
axes[0].set(title="M(ζ)", xticks=range(9), yticks=range(9), xticklabels=names, yticklabels=names)
fig.colorbar(image, ax=axes[0], shrink=0.8)
axes[1].barh(names, G)
axes[1].invert_yaxis()
axes[1].set(title="G(ζ)", xlabel="N or N·m")
image = axes[2].imshow(J, cmap="RdBu_r", vmin=-abs(J).max(), vmax=abs(J).max(), aspect="auto")
axes[2].set(title="J(ζ)", xticks=range(6), xticklabels=["φ_L", "φ_R", "q1", "q2", "q3", "q4"],
            yticks=range(6), yticklabels=["p_x", "p_y", "p_z", "φ", "θ", "ψ"])
fig.colorbar(image, ax=axes[2], shrink=0.8)
plt.show()
