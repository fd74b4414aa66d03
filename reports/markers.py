"""Generated text in a document: the text between two marker lines, replaced whole."""
import os


def replace_between(path, begin, end, text):
    """Replaces what lies between the lines `begin` and `end` of the file at `path` with `text`
    (written whole: temporary + rename).  Returns an error message, or None on success."""
    with open(path) as f:
        doc = f.read()
    if begin not in doc or end not in doc or doc.index(begin) > doc.index(end):
        return f"{path}: no {begin} ... {end} markers"
    head, rest = doc.split(begin, 1)
    _, tail = rest.split(end, 1)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(head + begin + "\n" + text + end + tail)
    os.replace(tmp, path)
    return None
