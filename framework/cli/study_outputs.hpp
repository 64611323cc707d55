// What `eval study` writes into its --out folder, shared by eval study and
// eval merge (which writes the same outputs) and read back by eval merge and
// eval tasks.
#pragma once

#include <filesystem>
#include <string>

#include "ilbert/study.hpp"

namespace ilbert::cli {

/// Checks --out before a study writes there: absent or empty, or with
/// --force holding only what `eval study` writes (which is then removed).
/// Throws InputError naming the folder or the entry otherwise.
void prepare_study_out(const std::filesystem::path& dir, bool force);

/// results.json, results.md and the plots of `r` into `out`, each atomically.
void write_outputs(const StudyResults& r, const std::filesystem::path& out);

/// The results.json in `dir`, parsed; InputError naming it if it is
/// unreadable or not a study's.
StudyResults read_study_results(const std::filesystem::path& dir);

}  // namespace ilbert::cli
