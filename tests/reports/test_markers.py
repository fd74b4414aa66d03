"""reports/markers.py: the text between two markers replaced, the rest kept (run by ctest)."""
import os
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "reports"))
import markers  # noqa: E402


class ReplaceBetween(unittest.TestCase):
    def write(self, text):
        fd, path = tempfile.mkstemp(suffix=".md")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        self.addCleanup(os.remove, path)
        return path

    def test_replaces_only_between_the_markers(self):
        path = self.write("head\n<!-- t:begin -->\nold\nlines\n<!-- t:end -->\ntail\n")
        self.assertIsNone(markers.replace_between(path, "<!-- t:begin -->", "<!-- t:end -->", "new\n"))
        with open(path) as f:
            self.assertEqual(f.read(), "head\n<!-- t:begin -->\nnew\n<!-- t:end -->\ntail\n")

    def test_missing_or_reversed_markers_leave_the_file_alone(self):
        for text in ["no markers\n", "<!-- t:end -->\nx\n<!-- t:begin -->\n"]:
            path = self.write(text)
            error = markers.replace_between(path, "<!-- t:begin -->", "<!-- t:end -->", "new\n")
            self.assertIn("no <!-- t:begin --> ... <!-- t:end --> markers", error)
            with open(path) as f:
                self.assertEqual(f.read(), text)


if __name__ == "__main__":
    unittest.main()
