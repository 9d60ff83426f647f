// read_text_file: every input file is refused with its reason before it is read when it cannot
// be a sensible input (missing, a directory, a FIFO, a device, unreadable, empty, too large).
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <fcntl.h>

#include <csignal>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "lqdg/host/text_file.hpp"
#include "support/peak_rss.hpp"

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

/// stdin replaced by `fd` for the scope.
class StdinFrom {
 public:
  explicit StdinFrom(int fd) : saved_(::dup(STDIN_FILENO)) { ::dup2(fd, STDIN_FILENO); }
  ~StdinFrom() {
    ::dup2(saved_, STDIN_FILENO);
    ::close(saved_);
  }
  StdinFrom(const StdinFrom&) = delete;
  StdinFrom& operator=(const StdinFrom&) = delete;

 private:
  int saved_;
};

/// A pipe whose write end a thread fills with `text`, `repeat` times, then closes.
class Pipe {
 public:
  Pipe(std::string text, std::size_t repeat = 1) {
    ::signal(SIGPIPE, SIG_IGN);  // a reader that stops early closes its end: EPIPE, not death
    int fds[2];
    if (::pipe(fds) != 0) std::abort();
    read_ = fds[0];
    writer_ = std::thread([w = fds[1], text = std::move(text), repeat] {
      for (std::size_t i = 0; i < repeat; ++i) {
        std::size_t done = 0;
        while (done < text.size()) {
          const ssize_t n = ::write(w, text.data() + done, text.size() - done);
          if (n <= 0) break;
          done += static_cast<std::size_t>(n);
        }
      }
      ::close(w);
    });
  }
  ~Pipe() {
    ::close(read_);
    writer_.join();
  }
  Pipe(const Pipe&) = delete;
  Pipe& operator=(const Pipe&) = delete;
  [[nodiscard]] int fd() const { return read_; }

 private:
  int read_ = -1;
  std::thread writer_;
};

TEST(TextStdin, ReadsAPipeAndRefusesEmptyOversizedOrADirectory) {
  {
    Pipe p("{\"kind\": \"lqr\"}");
    StdinFrom in(p.fd());
    const Result<std::string> r = read_text_stdin("the design problem", 1024);
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ(*r, "{\"kind\": \"lqr\"}");
  }
  {
    Pipe p("");
    StdinFrom in(p.fd());
    EXPECT_EQ(read_text_stdin("the design problem", 1024).message(),
              "stdin: cannot read the design problem: the input is empty");
  }
  {
    Pipe p(std::string(4096, 'x'), 1024);  // 4 MiB, far more than the limit: stops at it
    StdinFrom in(p.fd());
    EXPECT_EQ(read_text_stdin("the design problem", 16384).message(),
              "stdin: cannot read the design problem: the input is more than the limit of 16 KiB");
  }
  {
    const std::string big = write("big.json", std::string(20000, 'x'));
    const int fd = ::open(big.c_str(), O_RDONLY);
    StdinFrom in(fd);
    ::close(fd);
    EXPECT_EQ(read_text_stdin("the design problem", 16384).message(),
              "stdin: cannot read the design problem: the input is 20000 bytes, more than the "
              "limit of 16 KiB");
  }
  {
    const std::string dir = scratch("stdin_dir");
    ::mkdir(dir.c_str(), 0700);
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
    StdinFrom in(fd);
    ::close(fd);
    EXPECT_EQ(read_text_stdin("the design problem", 1024).message(),
              "stdin: cannot read the design problem: it is a directory");
  }
}

/// Every line of `in` as (text, length, too_long).
struct Got {
  std::string text;
  std::size_t length;
  bool too_long;
  bool operator==(const Got&) const = default;
};
std::vector<Got> all_lines(LineInput& in) {
  std::vector<Got> out;
  std::string_view line;
  std::size_t length = 0;
  for (;;) {
    const LineInput::Status st = in.next(line, length);
    if (st == LineInput::Status::end || st == LineInput::Status::error) break;
    out.push_back(Got{std::string(line), length, st == LineInput::Status::too_long});
  }
  return out;
}

TEST(LineInput, SplitsLinesAcrossReadsAndCutsOnlyTheLongOnes) {
  // Lines of random lengths around the buffer's size and the limit, from a pipe in odd chunks.
  std::mt19937 rng(5);
  constexpr std::size_t kMax = 1000;
  std::string text;
  std::vector<Got> expected;
  for (int i = 0; i < 400; ++i) {
    const std::size_t len = std::uniform_int_distribution<std::size_t>(0, 3)(rng) == 0
                                ? std::uniform_int_distribution<std::size_t>(0, 200'000)(rng)
                                : std::uniform_int_distribution<std::size_t>(0, 1100)(rng);
    std::string line(len, static_cast<char>('a' + i % 26));
    text += line + "\n";
    expected.push_back(Got{line.substr(0, kMax), len, len > kMax});
  }
  text += "last line without a newline";
  expected.push_back(Got{"last line without a newline", 27, false});
  const std::string path = write("lines.log", text);
  Result<LineInput> file = LineInput::open(path, "candump log", kMax);
  ASSERT_TRUE(file.ok()) << file.message();
  EXPECT_EQ(all_lines(*file), expected);
  Pipe p(text);
  StdinFrom in(p.fd());
  Result<LineInput> piped = LineInput::open("-", "candump log", kMax);
  ASSERT_TRUE(piped.ok()) << piped.message();
  EXPECT_EQ(piped->name(), "stdin");
  EXPECT_EQ(all_lines(*piped), expected);
}

TEST(LineInput, TakesFifosAndRefusesWhatCannotBeALog) {
  const std::string fifo = scratch("log_fifo");
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::thread writer([&] {  // the open waits for it, as a stream reader should
    std::ofstream(fifo) << "(1.0) can0 1404060A#E80F407B82E80FC3\n";
  });
  Result<LineInput> in = LineInput::open(fifo, "candump log", 1024);
  ASSERT_TRUE(in.ok()) << in.message();
  EXPECT_EQ(all_lines(*in),
            (std::vector<Got>{{"(1.0) can0 1404060A#E80F407B82E80FC3", 36, false}}));
  writer.join();

  const std::string dir = scratch("log_dir");
  ::mkdir(dir.c_str(), 0700);
  EXPECT_EQ(LineInput::open(dir, "candump log", 1024).message(),
            dir + ": cannot read candump log: it is a directory, not a file");
  EXPECT_EQ(LineInput::open("/dev/zero", "candump log", 1024).message(),
            "/dev/zero: cannot read candump log: it is a device, not a regular file");
  const std::string empty = write("empty.log", "");
  EXPECT_EQ(LineInput::open(empty, "candump log", 1024).message(),
            empty + ": cannot read candump log: the file is empty");
  EXPECT_EQ(LineInput::open(scratch("none.log"), "candump log", 1024).message(),
            scratch("none.log") + ": cannot read candump log: no such file");
}

TEST(LineInput, MemoryIsBoundedByTheLineLimitNotByTheInput) {
  // 128 MiB without a newline, then a line: std::getline would hold the 128 MiB (and double
  // its buffer on the way); LineInput keeps the first max_line bytes and counts the rest.
  const long before = test::peak_rss_kib();
  Pipe p(std::string(1U << 20U, 'z'), 128);
  StdinFrom in(p.fd());
  Result<LineInput> lines = LineInput::open("-", "candump log", 1024);
  ASSERT_TRUE(lines.ok());
  std::string_view line;
  std::size_t length = 0;
  ASSERT_EQ(lines->next(line, length), LineInput::Status::too_long);
  EXPECT_EQ(line, std::string(1024, 'z'));
  EXPECT_EQ(length, std::size_t{128} << 20U);
  EXPECT_EQ(lines->next(line, length), LineInput::Status::end);
  const long grew = test::peak_rss_kib() - before;
  EXPECT_LT(grew, 16 * 1024) << "peak RSS grew by " << grew << " KiB reading a 128 MiB line";
  RecordProperty("peak_rss_growth_kib", static_cast<int>(grew));
}

TEST(TextFile, SizesAreStatedAsTheHelpStatesThem) {
  EXPECT_EQ(size_text(16U << 20U), "16 MiB");
  EXPECT_EQ(size_text(512U << 10U), "512 KiB");
  EXPECT_EQ(size_text(1000), "1000 bytes");
  EXPECT_EQ(size_text(1), "1 byte");
}

}  // namespace
}  // namespace lqdg::host
