# Report generation (Python 3 + matplotlib reading run files) arrives with the
# reports issue; nothing to build yet.
