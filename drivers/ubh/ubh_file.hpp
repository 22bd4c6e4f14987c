// Reads a UrgBenri .ubh file line by line through UbhParser (the only I/O of drivers/ubh).
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "drivers/ubh/ubh_parser.hpp"

namespace refmap::ubh {

// nullopt (and *error set) if the file cannot be opened or read; damage inside is counted
// in the recording, never an error here.
std::optional<UbhRecording> read_ubh_file(const std::filesystem::path& path, std::string* error);

// True if the file's first byte is '[' (a UrgBenri header; SCIP replies and captures never
// start with it).
bool looks_like_ubh(const std::filesystem::path& path);

}  // namespace refmap::ubh
