// Reliability: the output policy (core/io.h), the CSV reader's line endings
// and messages, number parsing, and the hardened parsers (recording
// sidecars, model files, image headers). Each test is named after the case
// of issue 17 it guards.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "padface/capture/frame_source.h"
#include "padface/capture/recording.h"
#include "padface/core/csv.h"
#include "padface/core/io.h"
#include "padface/core/model_files.h"
#include "padface/core/text.h"

namespace padface {
namespace {

using capture::OpenRecording;
using capture::ParseRecordingSidecar;
using capture::PeekImageSize;
using capture::ReadImageBgr;
using capture::RecordingSidecarPath;

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("padface_reliab_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void Spit(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// --- Output policy ---------------------------------------------------------

TEST(OutputPolicy, OutputNamingTheInputIsRefused) {
  const fs::path d = TempDir("same");
  Spit(d / "x.mp4", "precious");
  fs::create_hard_link(d / "x.mp4", d / "alias.mp4");
  Status st = CheckOutputNotInput((d / "alias.mp4").string(), "--overlay", {(d / "x.mp4").string()});
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("--overlay"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("is the input"), std::string::npos);
  // Another file, or one not there yet, is fine.
  EXPECT_TRUE(CheckOutputNotInput((d / "y.mp4").string(), "-o", {(d / "x.mp4").string()}).ok());
  EXPECT_TRUE(CheckOutputNotInput("-", "-o", {(d / "x.mp4").string()}).ok());
  EXPECT_EQ(Slurp(d / "x.mp4"), "precious");
}

TEST(OutputPolicy, ConcurrentAtomicWritesKeepTheirNamesAndTheUmasksMode) {
  // Batch jobs write files from several threads: each write's temporary
  // name must be its own, and no file may get another mode than the umask
  // gives (reading the umask by setting it to 0 would leak 0666 to a file
  // another thread creates in that moment).
  const fs::path d = TempDir("concurrent");
  const mode_t old = ::umask(022);
  std::vector<std::thread> jobs;
  for (int t = 0; t < 4; ++t) {
    jobs.emplace_back([&d, t] {
      for (int i = 0; i < 50; ++i) {
        const std::string name = "f" + std::to_string(t) + "_" + std::to_string(i) + ".csv";
        ASSERT_TRUE(WriteFileAtomic((d / name).string(), name).ok());
      }
    });
  }
  for (std::thread& j : jobs) j.join();
  ::umask(old);
  int files = 0;
  for (const auto& e : fs::directory_iterator(d)) {
    ++files;
    struct stat st;
    ASSERT_EQ(::stat(e.path().c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0644u) << e.path();
    EXPECT_EQ(Slurp(e.path()), e.path().filename().string());
  }
  EXPECT_EQ(files, 200);  // no temporary left behind, none lost
}

TEST(OutputPolicy, AtomicWriteThroughASymlinkKeepsTheLink) {
  const fs::path d = TempDir("link");
  Spit(d / "target.csv", "old");
  fs::create_symlink("target.csv", d / "link.csv");
  ASSERT_TRUE(WriteFileAtomic((d / "link.csv").string(), "new").ok());
  EXPECT_TRUE(fs::is_symlink(d / "link.csv"));
  EXPECT_EQ(Slurp(d / "target.csv"), "new");
  // No temporary file is left behind.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d)) entries += e.path().filename() != "" ? 1 : 0;
  EXPECT_EQ(entries, 2);
}

TEST(OutputPolicy, AtomicWriteToADeviceWritesInPlace) {
  // /dev/null stays a character device (as root a rename would replace it).
  ASSERT_TRUE(WriteFileAtomic("/dev/null", "discarded").ok());
  struct stat st;
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  // A full device is an error with the reason, not success.
  Status full = WriteFileAtomic("/dev/full", "x");
  ASSERT_FALSE(full.ok());
  EXPECT_NE(full.error().message.find("No space left"), std::string::npos) << full.error().message;
}

TEST(OutputPolicy, DevStdoutRedirectedToAFileStaysALink) {
  // estimate -o /dev/stdout > file: the bytes go to the file through the
  // descriptor; /dev/stdout is not renamed over (as root it could be).
  const fs::path d = TempDir("devstdout");
  const std::string file = (d / "out.txt").string();
  std::fflush(stdout);
  const int saved = ::dup(1);
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  ASSERT_GE(fd, 0);
  ::dup2(fd, 1);
  ::close(fd);
  const Status st = WriteFileAtomic("/dev/stdout", "to the file\n");
  ::dup2(saved, 1);
  ::close(saved);
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_TRUE(fs::is_symlink("/dev/stdout"));
  EXPECT_EQ(Slurp(file), "to the file\n");
}

TEST(OutputPolicy, AtomicWriteToAFifoWritesInPlace) {
  const fs::path d = TempDir("fifo");
  const std::string fifo = (d / "pipe").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = Slurp(fifo); });
  ASSERT_TRUE(WriteFileAtomic(fifo, "through the pipe").ok());
  reader.join();
  EXPECT_EQ(got, "through the pipe");
  struct stat st;
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
}

TEST(OutputPolicy, ExistingFileSurvivesAFailedWrite) {
  const fs::path d = TempDir("keep");
  Spit(d / "keep.mp4", "precious");
  {
    auto out = AtomicOutput::Begin((d / "keep.mp4").string());
    ASSERT_TRUE(out.ok()) << out.error().message;
    EXPECT_NE(out->write_path(), (d / "keep.mp4").string());
    EXPECT_EQ(fs::path(out->write_path()).extension(), ".mp4");
    Spit(out->write_path(), "partial");
    // Destroyed without Commit(): the partial file goes, the old one stays.
  }
  EXPECT_EQ(Slurp(d / "keep.mp4"), "precious");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d)) entries += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(entries, 1);
  auto out = AtomicOutput::Begin((d / "keep.mp4").string());
  ASSERT_TRUE(out.ok());
  Spit(out->write_path(), "complete");
  ASSERT_TRUE(out->Commit().ok());
  EXPECT_EQ(Slurp(d / "keep.mp4"), "complete");
}

TEST(OutputPolicy, UnwritableFolderAndLongNameSayWhy) {
  Status st = WriteFileAtomic("/nonexistent-folder/x.csv", "x");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("No such file or directory"), std::string::npos)
      << st.error().message;
  const fs::path d = TempDir("long");
  st = WriteFileAtomic((d / std::string(300, 'a')).string(), "x");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("file name too long"), std::string::npos) << st.error().message;
  auto folder = ReadFile(d.string());
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("is a folder"), std::string::npos);
}

TEST(OutputPolicy, SecondWriterOfAFolderIsRefused) {
  const fs::path d = TempDir("lock");
  auto first = OutputLock::Acquire(d.string(), false);
  ASSERT_TRUE(first.ok()) << first.error().message;
  // flock locks belong to the open file description: a second open conflicts
  // even in one process, as another process would.
  auto second = OutputLock::Acquire(d.string(), false);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.error().message.find("another padface process (pid " +
                                        std::to_string(::getpid())),
            std::string::npos)
      << second.error().message;
  { OutputLock released = std::move(*first); }
  EXPECT_TRUE(OutputLock::Acquire(d.string(), false).ok());
}

TEST(OutputPolicy, DigestsTellFilesApart) {
  const fs::path d = TempDir("digest");
  Spit(d / "a", "frame,P\n0,0.1\n");
  Spit(d / "b", "frame,P\n0,0.2\n");
  auto a = FileDigest((d / "a").string()), b = FileDigest((d / "b").string());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NE(*a, *b);
  EXPECT_EQ(*a, DigestHex("frame,P\n0,0.1\n"));
  EXPECT_EQ(a->size(), 16u);
}

// --- CSV -------------------------------------------------------------------

TEST(Csv, ByteOrderMarkKeepsTheFirstColumn) {
  auto t = CsvTable::Parse("\xEF\xBB\xBFtime,P,A,D\n0,0.1,0.2,0.3\n", "bom.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  EXPECT_TRUE(t->Column("time").has_value());
  EXPECT_EQ(t->At(0, 0), "0");
}

TEST(Csv, CrOnlyAndCrlfLineEndingsGiveRows) {
  for (const std::string eol : {"\r", "\r\n", "\n"}) {
    auto t = CsvTable::Parse("a,b" + eol + "1,2" + eol + "3,4" + eol, "eol.csv");
    ASSERT_TRUE(t.ok()) << t.error().message;
    ASSERT_EQ(t->rows(), 2u);
    EXPECT_EQ(t->At(1, 1), "4");
    EXPECT_EQ(t->LineOf(1), 3u);
  }
}

TEST(Csv, QuotedNewlineIsPartOfTheField) {
  auto t = CsvTable::Parse("name,v\n\"two\nlines\",1\nnext,2\n", "q.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  ASSERT_EQ(t->rows(), 2u);
  EXPECT_EQ(t->At(0, 0), "two\nlines");
  EXPECT_EQ(t->LineOf(1), 4u);  // the line count goes on inside the quotes
  auto bad = CsvTable::Parse("name,v\nok,1\n\"never closed,2\n", "open.csv");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("open.csv:3: column 1"), std::string::npos)
      << bad.error().message;
  EXPECT_NE(bad.error().message.find("never closed"), std::string::npos);
}

TEST(Csv, CellFaultsNameFileLineAndColumn) {
  auto t = CsvTable::Parse("# comment, with a comma\ntime,P\n0,x\n", "f.csv");
  ASSERT_TRUE(t.ok()) << t.error().message;
  auto v = t->Number(0, 1);
  ASSERT_FALSE(v.ok());
  EXPECT_NE(v.error().message.find("f.csv:3: column 2 'P'"), std::string::npos)
      << v.error().message;
}

// --- Numbers ---------------------------------------------------------------

TEST(Numbers, OutOfRangeNumbersSayWhy) {
  auto big = ParseDouble("1e400");
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("too large"), std::string::npos) << big.error().message;
  auto tiny = ParseDouble("1e-400");
  ASSERT_FALSE(tiny.ok());
  EXPECT_NE(tiny.error().message.find("too small"), std::string::npos) << tiny.error().message;
  EXPECT_FALSE(ParseDouble("nan").ok());
  EXPECT_FALSE(ParseDouble("-inf").ok());
  EXPECT_TRUE(ParseDouble("0e-400").ok());
  auto i = ParseInt("99999999999999999999");
  ASSERT_FALSE(i.ok());
  EXPECT_NE(i.error().message.find("out of the range"), std::string::npos);
  EXPECT_EQ(FormatNumber(1.7976931348623157e308), "1.79769e+308");
  Status st = CheckNumberOption("--yaw", std::nan(""), -90, 90);
  ASSERT_FALSE(st.ok());
  EXPECT_EQ(st.error().message, "--yaw: must be a finite number in [-90, 90], got nan");
}

TEST(Numbers, DeeplyNestedJsonIsRefusedBeforeParsing) {
  const std::string deep = "{\"schema\": " + std::string(100000, '[') + "}";
  Status st = CheckJsonNesting(deep, kMaxJsonNesting, "deep.json");
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("nested deeper than 64"), std::string::npos);
  EXPECT_TRUE(CheckJsonNesting("{\"a\": \"[[[[[[\"}", 2, "s.json").ok());  // inside a string
}

// --- Model files -----------------------------------------------------------

TEST(ModelFiles, HundredThousandNestedBracketsInSchemaGiveAnError) {
  const std::string deep = "{\"schema\": " + std::string(100000, '[') + "}";
  auto m = ParsePadPepModel(deep, "deep.json");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("deep.json"), std::string::npos);
}

TEST(ModelFiles, NumberBeyondADoubleIsAnErrorNotAnAbort) {
  auto m = ParsePadPepModel("{\"schema\": \"padface.pad_pep\", \"version\": 1e400}", "big.json");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("big.json"), std::string::npos);
}

TEST(ModelFiles, TinyResidualSdAndHugeIntegersAreRefused) {
  auto text = ReadFile(std::string(PADFACE_TEST_SOURCE_ROOT) + "/models/pad_pep.json");
  ASSERT_TRUE(text.ok());
  nlohmann::json j = nlohmann::json::parse(*text);
  j["peps"]["3.2"]["residual_sd"] = 1e-300;
  auto m = ParsePadPepModel(j.dump(), "tiny.json");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("peps.3.2.residual_sd: must be in"), std::string::npos)
      << m.error().message;
  j = nlohmann::json::parse(*text);
  j["order"] = 4294967298ull;  // 2^32 + 2: truncated to 2 before
  m = ParsePadPepModel(j.dump(), "int.json");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("order"), std::string::npos);
  j = nlohmann::json::parse(*text);
  j["version"] = 4294967297ull;  // 2^32 + 1
  EXPECT_FALSE(ParsePadPepModel(j.dump(), "ver.json").ok());
  EXPECT_TRUE(ParsePadPepModel(*text, "ok.json").ok());
}

TEST(ModelFiles, FolderGivenAsModelFileSaysSo) {
  auto m = LoadPadPepModel(fs::temp_directory_path().string());
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("is a folder"), std::string::npos) << m.error().message;
}

// --- Recording sidecars ----------------------------------------------------

nlohmann::json GoodSidecar() {
  return {{"schema", "padface.recording"},
          {"version", 1},
          {"padface_version", "test"},
          {"source", {{"kind", "file"}, {"width", 64}, {"height", 48}, {"fps", 10.0}}},
          {"codec", "FFV1"},
          {"container", "matroska"},
          {"frame_count", 2},
          {"timestamps_s", {0.0, 0.1}}};
}

TEST(Sidecar, NumberBeyondADoubleIsAnErrorNotAnAbort) {
  const std::string text =
      "{\"schema\": \"padface.recording\", \"version\": 1, \"timestamps_s\": [1e400]}";
  auto s = ParseRecordingSidecar(text, "big.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("big.json"), std::string::npos);
}

TEST(Sidecar, HugeTimestampsAndIntegersAreRefused) {
  ASSERT_TRUE(ParseRecordingSidecar(GoodSidecar().dump(), "ok.json").ok());
  nlohmann::json j = GoodSidecar();
  j["timestamps_s"] = {0.0, 1e300};
  auto s = ParseRecordingSidecar(j.dump(), "t.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("timestamps_s[1]"), std::string::npos);
  EXPECT_LT(s.error().message.size(), 200u) << "a 300-digit number in the message";
  j = GoodSidecar();
  j["frame_count"] = 4294967298ull;  // 2^32 + 2
  s = ParseRecordingSidecar(j.dump(), "n.json");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("frame_count"), std::string::npos);
  j = GoodSidecar();
  j["source"]["width"] = 4294967360ull;  // 2^32 + 64
  EXPECT_FALSE(ParseRecordingSidecar(j.dump(), "w.json").ok());
}

TEST(Sidecar, SizeDisagreeingWithTheClipIsRefused) {
  const fs::path d = TempDir("sidecar_size");
  const std::string clip = std::string(PADFACE_TEST_SOURCE_ROOT) + "/recordings/avatar_pad_track.mp4";
  const std::string copy = (d / "clip.mp4").string();
  fs::copy_file(clip, copy);
  nlohmann::json j = GoodSidecar();
  j["source"]["width"] = 321;
  j["source"]["height"] = 123;
  Spit(RecordingSidecarPath(copy), j.dump());
  auto src = OpenRecording(copy);
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("321x123"), std::string::npos) << src.error().message;
}

// --- Images ----------------------------------------------------------------

TEST(Images, PngClaimingTwentyThousandSquaredIsRefusedBeforeDecoding) {
  const fs::path d = TempDir("bigpng");
  cv::Mat small(8, 8, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uchar> buf;
  ASSERT_TRUE(cv::imencode(".png", small, buf));
  // Rewrite the IHDR width and height to 20000 x 20000 (CRC left stale: the
  // check must come before any decoding).
  for (int k = 0; k < 2; ++k) {
    const uint32_t v = 20000;
    for (int b = 0; b < 4; ++b) buf[16 + 4 * k + b] = static_cast<uchar>(v >> (24 - 8 * b));
  }
  Spit(d / "big.png", std::string(buf.begin(), buf.end()));
  auto img = ReadImageBgr((d / "big.png").string());
  ASSERT_FALSE(img.ok());
  EXPECT_NE(img.error().message.find("20000x20000"), std::string::npos) << img.error().message;
  EXPECT_NE(img.error().message.find("before decoding"), std::string::npos);
}

TEST(Images, HeaderSizesOfEachFormat) {
  cv::Mat m(48, 64, CV_8UC3, cv::Scalar(9, 9, 9));
  for (const std::string ext : {".png", ".jpg", ".bmp", ".ppm"}) {
    std::vector<uchar> buf;
    ASSERT_TRUE(cv::imencode(ext, m, buf));
    auto size = PeekImageSize(std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
    ASSERT_TRUE(size.has_value()) << ext;
    EXPECT_EQ(size->width, 64) << ext;
    EXPECT_EQ(size->height, 48) << ext;
  }
  EXPECT_FALSE(PeekImageSize("not an image").has_value());
  EXPECT_FALSE(PeekImageSize("").has_value());
}

}  // namespace
}  // namespace padface
