#pragma once
// The one check of a file a command is about to write (issues 14, 16: outputs that destroyed
// inputs): `scenario --session/--trace`, `report --pdf`, `session synth`, `session from-trace
// --out`. Edge code, no real-time use.
#include "core/text/result.hpp"

#include <string>
#include <sys/types.h>
#include <vector>

namespace ns {

/// A file the command reads, as the refusal names it: {"the input", "rig.json"}.
struct OutputInput {
    std::string what; ///< "the trace", "the session", "the input"
    std::string path;
};

struct OutputPathRules {
    std::string option;              ///< how the command names the output: "--session", "--pdf", "--out"
    std::vector<OutputInput> inputs; ///< the command's inputs (missing ones are skipped)
    bool hasOverwriteOption = false; ///< the command has --overwrite (an existing file needs it)
    bool overwrite = false;          ///< --overwrite was given
};

/// Refuses, naming the output and the reason ("...; nothing written"): an output that is one of
/// the inputs (also through a symlink or a hard link: the same device and inode), anything but a
/// regular file (a directory, a FIFO, a device, a dangling symlink), and an existing file without
/// --overwrite where the command has that option. A path that does not exist yet is fine.
Status checkOutputPath(const std::string& path, const OutputPathRules& rules);

/// What a stat() mode that is not a regular file is, for a refusal: "a directory", "a named pipe
/// (FIFO)", "a character device", "a block device", "a socket", else "not a regular file". Shared
/// by every reader and writer of files that refuses by kind (core/config's too).
const char* fileKindOf(mode_t mode);

} // namespace ns
