// Outputs appear complete or not at all (util/files.h).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "asperity/util/files.h"

namespace asperity {
namespace {

namespace fs = std::filesystem;

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("asperity-files-test-" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

int entries(const fs::path& dir) { return int(std::distance(fs::directory_iterator(dir), {})); }

TEST(Files, AFailedWriteLeavesTheEarlierFileAndNoTemporary) {
  const fs::path dir = fresh_folder("failed"), target = dir / "image.png";
  write_file_atomically(target.string(), "earlier");
  EXPECT_THROW(write_through_temporary(target.string(),
                                       [](const std::string& temporary) {
                                         // The temporary keeps the extension (libraries pick the
                                         // format by it).
                                         EXPECT_EQ(fs::path(temporary).extension(), ".png");
                                         std::ofstream(temporary) << "half";
                                         throw std::runtime_error("renderer failed");
                                       }),
               std::runtime_error);
  EXPECT_EQ(read(target), "earlier");
  EXPECT_EQ(entries(dir), 1);
  write_file_atomically(target.string(), "later");
  EXPECT_EQ(read(target), "later");
  EXPECT_EQ(entries(dir), 1);
}

TEST(Files, AnInterruptRemovesTheTemporariesHeld) {
  const fs::path dir = fresh_folder("interrupt");
  const TemporaryFile held((dir / "scratch").string());
  std::ofstream(held.path()) << "scratch";
  {
    const TemporaryFile scoped((dir / "scoped").string());
    std::ofstream(scoped.path()) << "scoped";
  }
  EXPECT_FALSE(fs::exists(dir / "scoped"));  // its guard ended
  ASSERT_TRUE(fs::exists(held.path()));
  remove_temporary_files();  // what the SIGINT handler calls
  EXPECT_FALSE(fs::exists(held.path()));
}

// What a SIGKILLed asperity leaves (its image's temporary and POV-Ray's state file beside
// it) goes with the next write of that file; a running process's temporaries stay.
TEST(Files, TheNextWriteRemovesTemporariesOfEndedProcesses) {
  const fs::path dir = fresh_folder("ended");
  const pid_t ended = fork();
  if (ended == 0) _exit(0);
  ASSERT_GT(ended, 0);
  ASSERT_EQ(waitpid(ended, nullptr, 0), ended);
  const std::string tmp = ".image.tmp";
  for (const std::string& name :
       {tmp + std::to_string(ended) + ".png", tmp + std::to_string(ended) + ".pov-state",
        tmp + std::to_string(getppid()) + ".png", ".other.tmp" + std::to_string(ended) + ".png"})
    std::ofstream(dir / name) << "left";
  write_file_atomically((dir / "image.png").string(), "new");
  EXPECT_FALSE(fs::exists(dir / (tmp + std::to_string(ended) + ".png")));
  EXPECT_FALSE(fs::exists(dir / (tmp + std::to_string(ended) + ".pov-state")));
  EXPECT_TRUE(fs::exists(dir / (tmp + std::to_string(getppid()) + ".png")));  // its process runs
  EXPECT_TRUE(fs::exists(dir / (".other.tmp" + std::to_string(ended) + ".png")));  // another file's
  EXPECT_EQ(read(dir / "image.png"), "new");
  // A name without an extension has temporaries without one.
  std::ofstream(dir / (".notes.tmp" + std::to_string(ended))) << "left";
  write_file_atomically((dir / "notes").string(), "new");
  EXPECT_FALSE(fs::exists(dir / (".notes.tmp" + std::to_string(ended))));
}

TEST(Files, AMissingFolderIsAClearError) {
  try {
    write_file_atomically("/nonexistent-folder/out.json", "{}");
    FAIL() << "no error";
  } catch (const OutputPathError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "/nonexistent-folder/out.json: the folder /nonexistent-folder does not exist"),
              std::string::npos)
        << e.what();
  }
}

// /proc takes no new files, even from root: the error names the path given, not the temporary.
TEST(Files, AnUnwritableFolderIsAClearErrorNamingThePathGiven) {
  try {
    write_file_atomically("/proc/out.json", "{}");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/proc/out.json: cannot write"), std::string::npos) << what;
    EXPECT_EQ(what.find("tmp"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace asperity
