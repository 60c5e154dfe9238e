"""What the command line parses beyond click: value lists with ranges (--vary) and seed ranges (--seeds)."""

import pytest

from momaslope.cli.parsing import expand_values, parse_range, parse_seeds, split_values


@pytest.mark.parametrize("text, expected", [
    ("1..5", [1, 2, 3, 4, 5]), ("3..3", [3]), ("0..40:10", [0, 10, 20, 30, 40]), ("0..9:4", [0, 4, 8]),
    ("0..1:0.25", [0.0, 0.25, 0.5, 0.75, 1.0]), ("0..0.3:0.1", [0.0, 0.1, 0.2, 0.3]), ("-2..2:2", [-2, 0, 2]),
    ("pid", ["pid"]), ("[1,2]", ["[1,2]"]),
])
def test_parse_range(text, expected):
    assert parse_range(text) == expected


@pytest.mark.parametrize("text, fragment", [
    ("5..1", "below the start"), ("0..4:0", "step must be > 0"), ("0..4:-1", "step must be > 0"),
    ("a..b", "not a range"), ("0..1e9", "at most"),
])
def test_parse_range_rejects(text, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_range(text)


def test_seeds_and_vary_values():
    assert parse_seeds("1..3,10,20..22") == [1, 2, 3, 10, 20, 21, 22]
    assert expand_values("0..20:10,45,[1,2]") == ["0", "10", "20", "45", "[1,2]"]
    assert expand_values("0..0.2:0.1") == ["0.0", "0.1", "0.2"]
    for bad, fragment in [("1..3,2", "given twice"), ("x", "not a seed"), ("1.5", "not a seed"), ("", "no seeds"),
                          ("-1", "integers from 0")]:
        with pytest.raises(ValueError, match=fragment):
            parse_seeds(bad)


def test_split_values_keeps_lists_together():
    assert split_values("0, 15,[1,2,3],'a,b'") == ["0", "15", "[1,2,3]", "'a,b'"]
