#include "core/text/output_path.hpp"

#include <sys/stat.h>

namespace ns {

const char* fileKindOf(mode_t mode)
{
    if (S_ISDIR(mode)) return "a directory";
    if (S_ISFIFO(mode)) return "a named pipe (FIFO)";
    if (S_ISCHR(mode)) return "a character device";
    if (S_ISBLK(mode)) return "a block device";
    if (S_ISSOCK(mode)) return "a socket";
    return "not a regular file";
}

Status checkOutputPath(const std::string& path, const OutputPathRules& rules)
{
    struct stat link {};
    if (::lstat(path.c_str(), &link) != 0) return {}; // nothing there yet
    const std::string& what = path;
    const std::string& option = rules.option;
    struct stat out {};
    if (::stat(path.c_str(), &out) != 0)
        return Error{
            what, option + " names a symbolic link to nothing (it would be created through the link); nothing written"};
    for (const OutputInput& in : rules.inputs) {
        struct stat st {};
        if (!in.path.empty() && ::stat(in.path.c_str(), &st) == 0 && st.st_dev == out.st_dev && st.st_ino == out.st_ino)
            return Error{what, option + " names " + in.what + " " + in.path + "; nothing written"};
    }
    if (!S_ISREG(out.st_mode))
        return Error{what, option + " names " + fileKindOf(out.st_mode) + ", not a regular file; nothing written"};
    if (rules.hasOverwriteOption && !rules.overwrite)
        return Error{what, "a file of that name exists (give --overwrite to replace it); nothing written"};
    return {};
}

} // namespace ns
