// Outputs appear complete or not at all (util/files.h).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "util/files.h"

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
                                         // The temporary keeps the extension (libraries pick the format by it).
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

TEST(Files, AnUnwritableFolderIsAClearError) {
  try {
    write_file_atomically("/nonexistent-folder/out.json", "{}");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-folder/out.json: cannot write"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace asperity
