"""The contact history carried from one pair list to the next (dem.neighbours.carry_history): by pair, zero for a
new pair, and the old list read no further than its end (checked on the function as Python, where an index past
the end raises instead of reading memory beyond the array)."""
import numpy as np

from dem.neighbours import carry_history


def test_history_is_carried_by_pair_and_the_old_list_is_read_no_further_than_its_end():
    old_i, old_j = np.array([0, 0, 2]), np.array([1, 3, 5])
    history = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    # (0, 1) is gone, (0, 3) and (2, 5) kept, (1, 2) new, and (4, 6) new beyond the old list's last pair
    new_i, new_j = np.array([0, 1, 2, 4]), np.array([3, 2, 5, 6])
    expected = np.array([[3.0, 4.0], [0.0, 0.0], [5.0, 6.0], [0.0, 0.0]])
    for fn in (carry_history, carry_history.py_func):
        np.testing.assert_array_equal(fn(old_i, old_j, history, new_i, new_j), expected)
    # an empty old list: every pair new
    empty = carry_history.py_func(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, 2)), new_i, new_j)
    np.testing.assert_array_equal(empty, np.zeros((4, 2)))
