#pragma once
// Result files are written whole or not at all: content goes to a temporary
// file in the same directory, which is then renamed over the target.
#include <string>

namespace ocplab::control {

/// Creates the directory (and parents); throws std::runtime_error naming it.
void make_directory(const std::string& path);
/// Writes `content` to `path` atomically; throws std::runtime_error naming the path.
void write_file_atomically(const std::string& path, const std::string& content);

}  // namespace ocplab::control
