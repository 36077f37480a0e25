// Files appear complete or not at all: written to a temporary name in the same folder and
// renamed into place (a crash or interrupt leaves the previous file intact).
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace asperity {

// An output path that cannot be used as given (a folder, a symbolic link, a missing folder):
// bad input, reported before any work is done.
class OutputPathError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Throws OutputPathError unless `path` names a file that can be created or replaced whole: not
// a folder, not a symbolic link (replacing the file would replace the link, not what it points
// to, so asperity refuses rather than guess), in a folder that exists.
void check_output_path(const std::string& path);

// Writes `path` through `write`, which is given the temporary path to write
// (".<stem>.tmp<pid><extension>" in the same folder: the extension is kept for libraries that
// choose a format by it, and the pid keeps two processes apart), then renames it into place.
// If `write` throws, the temporary file is removed and `path` is untouched; if the process is
// interrupted meanwhile, remove_temporary_files() removes it (it is a TemporaryFile). The path
// is checked first (check_output_path), and errors name `path`, never the temporary.
void write_through_temporary(const std::string& path,
                             const std::function<void(const std::string& temporary)>& write);

void write_file_atomically(const std::string& path, const std::string& contents);

// Renames `from` to `to`, or copies and removes it when they lie on different file systems.
void move_file(const std::string& from, const std::string& to);

// The whole file as bytes; throws std::runtime_error naming the path when it cannot be read.
std::string read_text(const std::string& path);

// Removes the files in `folder` named PREFIX<pid>… whose process no longer runs: what a
// process killed by SIGKILL (which nothing catches) left behind of its temporaries.
void remove_files_of_ended_processes(const std::string& folder, const std::string& prefix);

// A file that must not outlive the work that makes it (a temporary output, a renderer's
// scratch file): removed when the guard ends, or by remove_temporary_files() if the process
// is interrupted first.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::string path);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int slot_;  // in the table remove_temporary_files() reads, or -1 when it was full
};

// Removes every TemporaryFile still held: what a SIGINT or SIGTERM handler calls before the
// process ends. Async-signal-safe.
void remove_temporary_files();

// An advisory lock on a folder, so that one run at a time owns it: flock(2) on
// FOLDER/.asperity-lock, which holds the owner's process id. The kernel releases it when the
// object ends or the process dies, however it dies (a crash or SIGKILL leaves no stale lock).
class FolderBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class FolderLock {
 public:
  // Creates the folder if needed. Without `wait`, throws FolderBusy naming the folder and the
  // process that holds it; with it, calls `waiting(pid)` once and blocks until it is free.
  FolderLock(const std::string& folder, bool wait, const std::function<void(long pid)>& waiting);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// A path's stem with everything but letters, digits, '-' and '_' turned into '_': the name
// every export derives its files from.
std::string safe_file_stem(const std::string& path);

}  // namespace asperity
