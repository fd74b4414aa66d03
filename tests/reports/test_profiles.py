"""reports/profiles.py against a performance profile worked out by hand (run by ctest)."""
import math
import os
import sys
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "reports"))
import profiles  # noqa: E402

# Three solvers on four problems (None: not solved); p3 is solved by nobody.
TIMES = {
    "A": {"p1": 1.0, "p2": 4.0, "p3": None, "p4": 3.0},
    "B": {"p1": 2.0, "p2": 2.0, "p3": None, "p4": None},
    "C": {"p1": None, "p2": 8.0, "p3": None},  # p4 missing (not solved); setUp adds it
}


class PerformanceProfile(unittest.TestCase):
    def setUp(self):
        self.times = {s: dict(v) for s, v in TIMES.items()}
        self.times["C"]["p4"] = 1.5

    def test_ratios_by_hand(self):
        r = profiles.performance_ratios(self.times)
        # p1: best 1 (A); p2: best 2 (B); p4: best 1.5 (C); p3: nobody.
        self.assertEqual(r["A"], {"p1": 1.0, "p2": 2.0, "p3": math.inf, "p4": 2.0})
        self.assertEqual(r["B"], {"p1": 2.0, "p2": 1.0, "p3": math.inf, "p4": math.inf})
        self.assertEqual(r["C"], {"p1": math.inf, "p2": 4.0, "p3": math.inf, "p4": 1.0})

    def test_profile_by_hand(self):
        rho = profiles.performance_profile(self.times, [1.0, 1.5, 2.0, 4.0, 100.0])
        # A: within 1 only p1; within 2 p1, p2, p4.  B: p2; then p1.  C: p4; p2 at 4.
        self.assertEqual(rho["A"], [0.25, 0.25, 0.75, 0.75, 0.75])
        self.assertEqual(rho["B"], [0.25, 0.25, 0.5, 0.5, 0.5])
        self.assertEqual(rho["C"], [0.25, 0.25, 0.25, 0.5, 0.5])

    def test_missing_problem_counts_as_not_solved(self):
        rho = profiles.performance_profile(TIMES, [1.0, 10.0])  # C never saw p4
        self.assertEqual(rho["C"], [0.0, 0.25])  # p2 only (8 / 2), and p4 goes to A (best 3)
        self.assertEqual(rho["A"], [0.5, 0.75])

    def test_iteration_floor(self):
        its = {"X": {"p": 0}, "Y": {"p": 2}}
        self.assertEqual(profiles.performance_ratios(its, floor=1.0), {"X": {"p": 1.0}, "Y": {"p": 2.0}})
        self.assertEqual(profiles.performance_ratios(its), {"X": {"p": 1.0}, "Y": {"p": math.inf}})

    def test_measures_from_compare_rows(self):
        rows = [
            {"scenario": "s1", "solver": "ipopt", "solved": True, "time_median_s": 0.5, "iterations": 10},
            {"scenario": "s1", "solver": "rti", "solved": False, "status": "unsupported", "time_median_s": None},
            {"scenario": "s2", "solver": "ipopt", "solved": False, "time_median_s": 0.2, "iterations": 3000},
            {"scenario": "s2", "solver": "rti", "solved": True, "time_median_s": 0.1, "iterations": 4},
        ]
        m = profiles.measures_from_rows(rows, "time_median_s")
        self.assertEqual(m, {"ipopt": {"s1": 0.5, "s2": None}, "rti": {"s1": None, "s2": 0.1}})
        rho = profiles.performance_profile(profiles.measures_from_rows(rows, "iterations"), [1.0], floor=1.0)
        self.assertEqual(rho, {"ipopt": [0.5], "rti": [0.5]})


if __name__ == "__main__":
    unittest.main()
