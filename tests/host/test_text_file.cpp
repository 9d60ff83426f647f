// read_text_file: every input file is refused with its reason before it is read when it cannot
// be a sensible input (missing, a directory, a FIFO, a device, unreadable, empty, too large).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <string>

#include "lqdg/host/text_file.hpp"

namespace lqdg::host {
namespace {

std::string scratch(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "lqdg_text_file_" + std::to_string(::getpid());
  ::mkdir(dir.c_str(), 0700);
  return dir + "/" + name;
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = scratch(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

TEST(TextFile, ReadsARegularFileWhole) {
  const std::string text = "a = 1\n\0b = 2\n";
  const Result<std::string> r = read_text_file(write("ok.toml", text), "config file", 1024);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(*r, text);
}

TEST(TextFile, RefusesWhatIsNotARegularFileWithTheReason) {
  const std::string missing = scratch("none.toml");
  EXPECT_EQ(read_text_file(missing, "config file", 1024).message(),
            missing + ": cannot read config file: no such file");
  const std::string dir = scratch("a_dir");
  ::mkdir(dir.c_str(), 0700);
  EXPECT_EQ(read_text_file(dir, "config file", 1024).message(),
            dir + ": cannot read config file: it is a directory, not a file");
  const std::string fifo = scratch("a_fifo");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // No writer: a blocking open would hang; it is refused at once.
  EXPECT_EQ(read_text_file(fifo, "scenario file", 1024).message(),
            fifo + ": cannot read scenario file: it is a FIFO (named pipe), not a regular file");
  EXPECT_EQ(read_text_file("/dev/null", "key file", 1024).message(),
            "/dev/null: cannot read key file: it is a device, not a regular file");
  EXPECT_EQ(read_text_file("", "config file", 1024).message(),
            "cannot read config file: the path is empty");
}

TEST(TextFile, RefusesEmptyAndTooLargeFilesBeforeReading) {
  const std::string empty = write("empty.toml", "");
  EXPECT_EQ(read_text_file(empty, "config file", 1024).message(),
            empty + ": cannot read config file: the file is empty");
  const std::string big = write("big.toml", std::string(1025, 'x'));
  EXPECT_EQ(read_text_file(big, "config file", 1024).message(),
            big + ": cannot read config file: the file is 1025 bytes, more than the limit of 1 KiB");
  EXPECT_TRUE(read_text_file(big, "config file", 1025).ok());
}

TEST(TextFile, RefusesAnUnreadableFile) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file; mode 000 proves nothing here";
  const std::string locked = write("locked.toml", "x = 1\n");
  ASSERT_EQ(::chmod(locked.c_str(), 0), 0);
  EXPECT_EQ(read_text_file(locked, "config file", 1024).message(),
            locked + ": cannot read config file: permission denied (check the file's mode and owner)");
}

TEST(TextFile, SizesAreStatedAsTheHelpStatesThem) {
  EXPECT_EQ(size_text(16U << 20U), "16 MiB");
  EXPECT_EQ(size_text(512U << 10U), "512 KiB");
  EXPECT_EQ(size_text(1000), "1000 bytes");
  EXPECT_EQ(size_text(1), "1 byte");
}

}  // namespace
}  // namespace lqdg::host
