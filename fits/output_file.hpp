#pragma once
// Writing a result file so that a reader never sees half of it: the text goes to
// `<path>.tmp.<pid>` in the same directory, is fsynced, and only then replaces `path` by
// rename(2), which is atomic on POSIX file systems. A failed write removes the temporary file
// and leaves any previous `path` untouched. A process killed between the fsync and the rename
// cannot remove its temporary: the next successful write to `path` removes every
// `<path>.tmp.<pid>` whose process no longer exists.
#include <functional>
#include <string>

namespace vdvp::fits {

// Writes `text` to the temporary file, fsyncs it, calls `before_rename` (may be empty; the
// caller commits what must exist before the file does, e.g. the database fits row), renames
// and fsyncs the directory. Throws InputError naming `path` when writing, syncing or renaming
// fails; an exception from `before_rename` also removes the temporary file and propagates.
void write_file_atomic(const std::string& path, const std::string& text,
                       const std::function<void()>& before_rename = {});

}  // namespace vdvp::fits
