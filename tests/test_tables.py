"""Numeric CSV tables: columns checked, every cell by line and column."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.support.tables import check_magnitude, check_ranges, read_columns, read_text


@settings(max_examples=50, deadline=None)
@given(st.lists(st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3), min_size=1,
                max_size=20), st.booleans())
def test_the_columns_come_back_in_their_order_whatever_the_files(rows, with_optional):
    """A file with the optional column first and the required ones shuffled: the values by
    column name, required first."""
    header = ["c", "a", "b"] if with_optional else ["b", "a"]
    body = [[r[2], r[0], r[1]] if with_optional else [r[1], r[0]] for r in rows]
    text = ",".join(header) + "\n" + "\n".join(",".join(repr(x) for x in r) for r in body)
    names, got = read_columns(text + "\n", "t.csv", ("a", "b"), ("c",))
    assert names == (["a", "b", "c"] if with_optional else ["a", "b"])
    expected = np.array(rows)[:, :3 if with_optional else 2]
    assert np.array_equal(got, expected)


@pytest.mark.parametrize(("text", "needle"), [
    ("a\n1\n", "lacks the columns b"), ("a,b,z\n1,2,3\n", "unknown columns z"),
    ("a,b,a\n1,2,3\n", "repeats the columns a"), ("a,b\n1\n", "line 2: 1 values"),
    ("a,b\n1,x\n", "line 2, column b: 'x' is not a number"),
    ("a,b\n1,inf\n", "line 2, column b: 'inf' is not finite"), ("a,b\n", "0 rows"),
])
def test_a_bad_table_names_its_line_and_column(text, needle):
    with pytest.raises(InvalidInput, match=needle):
        read_columns(text, "t.csv", ("a", "b"), ("c",))


def test_a_file_that_is_not_text_is_refused(tmp_path):
    (tmp_path / "x.csv").write_bytes(b"\xff\x00")
    with pytest.raises(InvalidInput, match="not UTF-8"):
        read_text(tmp_path / "x.csv", "table")


def test_check_ranges_names_the_first_cell_outside_and_the_range():
    lo, hi = np.array([0.9, -1.0]), np.array([1.7, 1.0])
    rows = np.array([[1.0, 0.0], [1.2, 1.0 + 5e-10], [1.8, 0.0]])
    with pytest.raises(InvalidInput, match=r"^f\.csv: line 3, column b: 1 is outside the "
                                           r"joint's range \[-1, 1\]$"):
        check_ranges(rows, lo, hi, "f.csv", ("a", "b"))
    with pytest.raises(InvalidInput, match=r"line 4, column a: 1\.8 is outside the joint's "
                                           r"range \[0\.9, 1\.7\]$"):
        check_ranges(rows, lo, hi, "f.csv", ("a", "b"), slack=1e-9)  # the slack is not said
    check_ranges(rows[:2], lo, hi, "f.csv", ("a", "b"), slack=1e-9)


def test_check_magnitude_names_the_first_cell_beyond():
    rows = np.array([[1.0, -2.0], [1e308, 3.0], [0.0, -1e9]])
    with pytest.raises(InvalidInput, match=r"^f\.csv: line 3, column x: 1e\+308 is beyond "
                                           r"100 m$"):
        check_magnitude(rows, 100.0, "f.csv", "xy", "m")
    check_magnitude(rows[:1], 2.0, "f.csv", "xy", "m")
