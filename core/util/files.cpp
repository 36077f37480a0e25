#include "asperity/util/files.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace asperity {

namespace {

// The temporary files held, for remove_temporary_files(): a fixed table, because a signal
// handler may neither allocate nor lock. A file that finds no free slot (more than kSlots at
// once) or whose path is longer than kPathBytes is still removed by its guard; an interrupt
// just leaves it behind.
constexpr int kSlots = 64;
constexpr std::size_t kPathBytes = 4096;
constexpr int kFree = 0, kFilling = 1, kHeld = 2;
struct TemporarySlot {
  std::atomic<int> state{kFree};
  char path[kPathBytes];
};
static_assert(std::atomic<int>::is_always_lock_free, "read from a signal handler");
TemporarySlot temporaries[kSlots];

}  // namespace

TemporaryFile::TemporaryFile(std::string path) : path_(std::move(path)), slot_(-1) {
  if (path_.size() >= kPathBytes) return;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (!temporaries[i].state.compare_exchange_strong(expected, kFilling)) continue;
    std::memcpy(temporaries[i].path, path_.c_str(), path_.size() + 1);
    temporaries[i].state.store(kHeld);
    slot_ = i;
    return;
  }
}

TemporaryFile::~TemporaryFile() {
  std::error_code ignored;
  std::filesystem::remove(path_, ignored);  // nothing there once renamed into place
  if (slot_ >= 0) temporaries[slot_].state.store(kFree);
}

void remove_files_of_ended_processes(const std::string& folder_name, const std::string& prefix) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path folder = folder_name.empty() ? fs::path(".") : fs::path(folder_name);
  for (fs::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::size_t digits =
        std::min(name.find_first_not_of("0123456789", prefix.size()), name.size()) - prefix.size();
    if (digits == 0 || digits > 9) continue;
    const pid_t pid = pid_t(std::stol(name.substr(prefix.size(), digits)));
    std::error_code ignored;  // another process may have removed it first
    if (pid != getpid() && kill(pid, 0) != 0 && errno == ESRCH) fs::remove(it->path(), ignored);
  }
}

void check_output_path(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (fs::is_symlink(st))
    throw OutputPathError(path +
                          ": is a symbolic link; asperity replaces files whole and would "
                          "replace the link itself, so give the path it points to");
  if (fs::is_directory(st)) throw OutputPathError(path + ": is a folder; give a file name in it");
  const fs::path folder = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  if (!fs::is_directory(folder, ec))
    throw OutputPathError(path + ": the folder " + folder.string() + " does not exist");
}

void write_through_temporary(const std::string& path,
                             const std::function<void(const std::string&)>& write) {
  namespace fs = std::filesystem;
  check_output_path(path);
  const fs::path target(path);
  std::string prefix = ".";  // appended piece by piece: GCC 12 warns falsely on "." + a string
  prefix += target.stem().string();
  prefix += ".tmp";
  // A process killed by SIGKILL (which nothing catches) leaves its temporaries behind: the next
  // write of the same file removes them (POV-Ray's ".pov-state" beside the image's too).
  remove_files_of_ended_processes(target.parent_path().string(), prefix);
  std::string name = prefix + std::to_string(getpid());
  name += target.extension().string();
  const TemporaryFile temporary((target.parent_path() / name).string());
  // A library's message names the file it was given: the user gave `path`.
  const auto naming_path = [&](std::string message) {
    for (std::size_t at; (at = message.find(temporary.path())) != std::string::npos;)
      message.replace(at, temporary.path().size(), path);
    for (std::size_t at; (at = message.find(name)) != std::string::npos;)
      message.replace(at, name.size(), target.filename().string());
    return message;
  };
  try {
    write(temporary.path());
  } catch (const std::exception& e) {
    const std::string message = naming_path(e.what());
    if (message == e.what()) throw;  // keeps its type (a renderer's error, say)
    throw std::runtime_error(message);
  }
  std::error_code ec;
  fs::rename(temporary.path(), target, ec);
  if (ec) throw std::runtime_error(path + ": cannot write (" + ec.message() + ")");
}

void move_file(const std::string& from, const std::string& to) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::rename(from, to, ec);
  if (!ec) return;
  if (ec != std::errc::cross_device_link)
    throw std::runtime_error(to + ": cannot move " + from + " there (" + ec.message() + ")");
  fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  fs::remove(from);
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  write_through_temporary(path, [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << contents;
    out.close();  // a full disk may only show when the last block is written
    if (!out) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  });
}

void remove_temporary_files() {
  for (TemporarySlot& s : temporaries)
    if (s.state.load() == kHeld) unlink(s.path);
}

FolderLock::FolderLock(const std::string& folder, bool wait,
                       const std::function<void(long pid)>& waiting) {
  namespace fs = std::filesystem;
  fs::create_directories(folder);
  const std::string path = (fs::path(folder) / ".asperity-lock").string();
  fd_ = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot open (" + std::strerror(errno) + ")");
  if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK) {
      close(fd_);
      throw std::runtime_error(path + ": cannot lock (" + std::strerror(errno) + ")");
    }
    char buf[32] = {};
    const ssize_t n = pread(fd_, buf, sizeof buf - 1, 0);
    const long holder = n > 0 ? std::atol(buf) : 0;
    if (!wait) {
      close(fd_);
      throw FolderBusy(folder + " is in use by another run (process " + std::to_string(holder) +
                       "); wait for it, pass --wait, or choose another folder");
    }
    if (waiting) waiting(holder);
    while (flock(fd_, LOCK_EX) != 0)
      if (errno != EINTR) {
        close(fd_);
        throw std::runtime_error(path + ": cannot lock (" + std::strerror(errno) + ")");
      }
  }
  // The note of who holds it, for a second run's message (the lock holds without it).
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd_, 0) == 0) (void)!pwrite(fd_, pid.data(), pid.size(), 0);
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) close(fd_);  // closing releases the lock
}

std::string safe_file_stem(const std::string& path) {
  std::string stem;
  for (char c : std::filesystem::path(path).stem().string())
    stem += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return stem;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace asperity
