#pragma once
// What the atomic writers (mesh files, images) replace: the file a symbolic
// link names rather than the link, keeping the replaced file's permissions.
#include <string>

namespace geom::detail {

/// The file that writing to `path` should replace: `path` itself, or, when it
/// is a symbolic link (a chain of them), the file it finally names (which
/// need not exist yet). A link loop is left as it is (the write then fails
/// or replaces the link).
[[nodiscard]] std::string output_target(const std::string& path);

/// Gives the open file `fd` the permission bits of the existing regular file
/// `target` (nothing when there is none): replacing a private file must not
/// make it world-readable. Returns false only when fchmod fails.
bool keep_mode(int fd, const std::string& target);

/// True when `target` exists and is neither a regular file nor a folder (a
/// character or block device, a FIFO, a socket): such a target is written
/// into, not replaced by a renamed temporary file.
[[nodiscard]] bool is_special_file(const std::string& target);

}  // namespace geom::detail
