// File helpers every stage uses: atomic writes (a learned model and every
// confirmed refinement survive a kill -9), flushed appends, YAML reading with
// located errors.
#pragma once

#include <yaml-cpp/yaml.h>
#include <filesystem>
#include <string>
#include <string_view>

namespace ilbert {

/// Writes `content` to `path` through a temporary file in the same folder,
/// fsync, then rename: a reader sees the old file or the new one, never half.
/// Throws InputError naming the path if it cannot be written.
void write_file_atomic(const std::filesystem::path& path, std::string_view content);

/// Appends one line (a '\n' is added) and fsyncs before returning.
void append_line_durable(const std::filesystem::path& path, std::string_view line);

/// Reads a whole file. Throws InputError naming the path.
std::string read_file(const std::filesystem::path& path);

/// Parses a YAML file. A syntax error becomes an InputError at its line and
/// column; a missing or unreadable file an InputError naming it.
YAML::Node load_yaml_file(const std::filesystem::path& path);

}  // namespace ilbert
