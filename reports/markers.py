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


def table_command(argv, usage, name, table, begin, end):
    """The command line of a table script: `<script> DIR [--update FILE]`.  table(DIR) builds
    the text; without --update it goes to stdout, with it it replaces the text between the
    markers in FILE.  Returns the exit code: 2 for bad arguments or an unreadable input (the
    message prefixed with `name`), else 0."""
    import sys
    if len(argv) not in (2, 4) or (len(argv) == 4 and argv[2] != "--update"):
        print(usage, file=sys.stderr)
        return 2
    try:
        text = table(argv[1])
    except (OSError, ValueError, KeyError) as e:
        print(f"{name}: error: {e}", file=sys.stderr)
        return 2
    if len(argv) == 2:
        sys.stdout.write(text)
        return 0
    error = replace_between(argv[3], begin, end, text)
    if error:
        print(f"{name}: error: {error}", file=sys.stderr)
        return 2
    print(f"{name}: updated {argv[3]}")
    return 0
