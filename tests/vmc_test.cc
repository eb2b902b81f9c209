// VMC protocol output: the blendshape table, the values it gives, the head
// rotation's signs, the bundles' sizes, and a real receiver: liblo's oscdump
// (Debian liblo-tools) listening on a loopback port while a recording plays
// through the pipeline into a VmcSink. Never sends anywhere but 127.0.0.1.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "padface/capture/recording.h"
#include "padface/core/emotion_words.h"
#include "padface/core/model_files.h"
#include "padface/runtime/frame_sink.h"
#include "padface/runtime/vmc.h"
#include "padface/synth/forward.h"
#include "test_support.h"

namespace padface::runtime {
using synth::PadToPeps;
using tracking::HeadPose;
namespace {

using capture::Frame;
using capture::OpenRecording;

namespace fs = std::filesystem;

// Apple's ARKitBlendShapeLocation names (the "perfect sync" set), written
// out here independently of the table under test.
const std::set<std::string> kArkit52 = {
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight",
    "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight", "jawForward",
    "jawLeft", "jawRight", "jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft",
    "mouthRight", "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft",
    "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight", "mouthUpperUpLeft",
    "mouthUpperUpRight", "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft",
    "browOuterUpRight", "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft",
    "noseSneerRight", "tongueOut"};

std::set<std::string> NamesOf(VmcNameSet s) {
  std::set<std::string> out;
  for (const VmcBlendshape& b : DefaultVmcMapping().Set(s)) out.insert(b.name);
  return out;
}

const VmcBlendshape& Shape(VmcNameSet s, const std::string& name) {
  for (const VmcBlendshape& b : DefaultVmcMapping().Set(s))
    if (b.name == name) return b;
  throw std::runtime_error("no blendshape " + name);
}

TEST(VmcMapping, TheShippedTableHasEverySetsNames) {
  const VmcMapping& m = DefaultVmcMapping();
  EXPECT_EQ(m.version, 1);
  EXPECT_EQ(NamesOf(VmcNameSet::kArkit), kArkit52);
  const std::set<std::string> vrm0 = {"Joy", "Angry", "Sorrow", "Fun", "A", "I", "U", "E", "O",
                                      "Blink", "Blink_L", "Blink_R", "LookUp", "LookDown",
                                      "LookLeft", "LookRight"};
  EXPECT_EQ(NamesOf(VmcNameSet::kVrm0), vrm0);
  const std::set<std::string> vrm1 = {"happy", "angry", "sad", "relaxed", "surprised", "aa", "ih",
                                      "ou", "ee", "oh", "blink", "blinkLeft", "blinkRight",
                                      "lookUp", "lookDown", "lookLeft", "lookRight"};
  EXPECT_EQ(NamesOf(VmcNameSet::kVrm1), vrm1);
  // The file in the repository is the one compiled in.
  auto file = LoadVmcMapping(test::SourceRoot() + "/models/vmc_blendshapes.json");
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->Set(VmcNameSet::kArkit).size(), 52u);
}

TEST(VmcMapping, BadTablesAreRefusedNamingTheField) {
  const std::string head = R"({"schema": "padface.vmc_blendshapes", "version": 1,
      "emotion": {"radius": 0.6, "sigma_full": 0.15, "sigma_zero": 0.45}, "sets": {)";
  const std::string rest = R"("vrm1": {"aa": {"peps": {"3.1": 1}}}, "arkit": {"jawOpen": {"peps": {"4.1": 1}}}}})";
  struct Case {
    std::string text, expect;
  } cases[] = {
      {head + R"("vrm0": {"Joy": {"emotion": "hapy"}}, )" + rest, "sets.vrm0.Joy.emotion"},
      {head + R"("vrm0": {"A": {"peps": {"3.9": 1}}}, )" + rest, "sets.vrm0.A.peps.3.9"},
      {head + R"("vrm0": {"A": {"peps": {"3.1": 1e400}}}, )" + rest, "not valid JSON"},
      {head + R"("vrm0": {"A": {"peps": {"3.1": 9}}}, )" + rest, "sets.vrm0.A.peps.3.1"},
      {head + R"("vrm0": {"A": {"pep": {"3.1": 1}}}, )" + rest, "sets.vrm0.A"},
      {head + R"("vrm9": {"A": {"peps": {"3.1": 1}}}, )" + rest, "sets.vrm9"},
      {head + rest, "sets.vrm0: missing"},
      {R"({"schema": "padface.vmc_blendshapes", "version": 2})", "version"},
      {R"({"schema": "padface.pad_pep", "version": 1})", "schema"},
      {R"({"schema": "padface.vmc_blendshapes", "version": 1, "extra": 1})", "extra: unknown field"},
  };
  for (const Case& c : cases) {
    auto m = ParseVmcMapping(c.text, "t.json");
    ASSERT_FALSE(m.ok()) << c.text;
    EXPECT_NE(m.error().message.find("t.json: "), std::string::npos) << m.error().message;
    EXPECT_NE(m.error().message.find(c.expect), std::string::npos) << m.error().message;
  }
}

TEST(VmcMapping, PresetsFollowThePadAndFadeWithItsSigma) {
  const VmcMapping& m = DefaultVmcMapping();
  const Pad happy = FindWord("happy")->pad, sad = FindWord("sad")->pad;
  const Peps none;
  const double sure = VmcEmotionGate(m, {0.1, 0.1, 0.1});
  EXPECT_DOUBLE_EQ(sure, 1.0);
  EXPECT_DOUBLE_EQ(VmcEmotionGate(m, {0.5, 0.5, 0.5}), 0.0);
  EXPECT_DOUBLE_EQ(VmcEmotionGate(m, {NAN, 0.1, 0.1}), 0.0);
  const double mid = VmcEmotionGate(m, {0.3, 0.3, 0.3});
  EXPECT_GT(mid, 0.3);
  EXPECT_LT(mid, 0.7);
  const VmcBlendshape& joy = Shape(VmcNameSet::kVrm0, "Joy");
  const VmcBlendshape& sorrow = Shape(VmcNameSet::kVrm0, "Sorrow");
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, joy, happy, sure, none), 1.0);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, joy, sad, sure, none), 0.0);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, sorrow, sad, sure, none), 1.0);
  EXPECT_NEAR(VmcBlendValue(m, joy, happy, mid, none), mid, 1e-12);
  const Pad halfway{happy.p / 2, happy.a / 2, happy.d / 2};
  const double v = VmcBlendValue(m, joy, halfway, sure, none);
  EXPECT_GT(v, 0.2);
  EXPECT_LT(v, 0.8);
}

TEST(VmcMapping, ShapesFollowThePepsWithTheirSignsAndSides) {
  const VmcMapping& m = DefaultVmcMapping();
  Peps p;
  p[PepId::k2_1L] = -1.0;  // the performer's left eye closed
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kVrm0, "Blink_L"), {}, 1, p), 1.0);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kVrm0, "Blink_R"), {}, 1, p), 0.0);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kArkit, "eyeBlinkLeft"), {}, 1, p), 1.0);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kArkit, "eyeWideLeft"), {}, 1, p), 0.0);
  p = Peps();
  p[PepId::k3_2] = 0.5;  // corners up
  EXPECT_NEAR(VmcBlendValue(m, Shape(VmcNameSet::kArkit, "mouthSmileLeft"), {}, 1, p), 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kArkit, "mouthFrownLeft"), {}, 1, p), 0.0);
  p = Peps();
  p[PepId::k4_1] = 2.0;  // far past the range: clamped
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kVrm1, "aa"), {}, 1, p), 1.0);
  p[PepId::k4_1] = NAN;
  EXPECT_DOUBLE_EQ(VmcBlendValue(m, Shape(VmcNameSet::kVrm1, "aa"), {}, 1, p), 0.0);
}

// Rotates v by the unit quaternion (x, y, z, w): v + 2 w (u x v) + 2 u x (u x v).
std::array<double, 3> Rotate(const std::array<float, 4>& q, std::array<double, 3> v) {
  const double ux = q[0], uy = q[1], uz = q[2], w = q[3];
  const double cx = uy * v[2] - uz * v[1], cy = uz * v[0] - ux * v[2], cz = ux * v[1] - uy * v[0];
  const double dx = uy * cz - uz * cy, dy = uz * cx - ux * cz, dz = ux * cy - uy * cx;
  return {v[0] + 2 * (w * cx + dx), v[1] + 2 * (w * cy + dy), v[2] + 2 * (w * cz + dz)};
}

TEST(VmcHead, TheHeadTurnsBowsAndTiltsTheWayThePerformerDoes) {
  // Unity's frame: the model faces +z, its own left is -x, up is +y.
  const double a = 0.3;
  auto yaw = VmcHeadQuaternion(a, 0, 0, 1.0);  // toward the performer's left
  auto f = Rotate(yaw, {0, 0, 1});
  EXPECT_NEAR(f[0], -std::sin(a), 1e-6);
  EXPECT_NEAR(f[2], std::cos(a), 1e-6);
  auto pitch = VmcHeadQuaternion(0, a, 0, 1.0);  // bowing
  f = Rotate(pitch, {0, 0, 1});
  EXPECT_NEAR(f[1], -std::sin(a), 1e-6);
  auto roll = VmcHeadQuaternion(0, 0, a, 1.0);  // toward the right shoulder
  f = Rotate(roll, {0, 1, 0});
  EXPECT_NEAR(f[0], std::sin(a), 1e-6);
  // A fraction of each angle (the neck's share), and unit length.
  auto part = VmcHeadQuaternion(a, 0, 0, 0.4);
  f = Rotate(part, {0, 0, 1});
  EXPECT_NEAR(f[0], -std::sin(0.4 * a), 1e-6);
  auto any = VmcHeadQuaternion(0.2, -0.1, 0.3, 1.0);
  EXPECT_NEAR(any[0] * any[0] + any[1] * any[1] + any[2] * any[2] + any[3] * any[3], 1.0, 1e-6);
}

VmcFrame FrameWith(VmcNameSet set, bool tracking) {
  Frame frame;
  frame.timestamp_s = 1.5;
  PipelineFrame p;
  p.ok = tracking;
  p.analysis.has_peps = tracking;
  p.analysis.peps.value[PepId::k3_1] = 0.4;
  p.analysis.pose = HeadPose{0.2, 0.1, -0.05};
  p.estimate.pad = FindWord("happy")->pad;
  p.estimate.sigma = {0.1, 0.1, 0.1};
  return VmcFrameOf(DefaultVmcMapping(), set, VmcShapes::kRaw, nullptr, frame, p);
}

TEST(VmcBundles, OneBundlePerFrameForVrmAndMtuSizedBundlesForArkit) {
  for (VmcNameSet set : {VmcNameSet::kVrm0, VmcNameSet::kVrm1}) {
    auto b = VmcBundles(FrameWith(set, true));
    ASSERT_TRUE(b.ok()) << b.error().message;
    ASSERT_EQ(b->size(), 1u) << VmcNameSetName(set);
    EXPECT_LE(b->front().size(), 1472u);
    EXPECT_EQ(b->front().compare(0, 8, std::string("#bundle\0", 8)), 0);
    const std::string& s = b->front();
    EXPECT_LT(s.find("/VMC/Ext/OK"), s.find("/VMC/Ext/Bone/Pos"));
    EXPECT_LT(s.find("/VMC/Ext/Blend/Val"), s.find("/VMC/Ext/Blend/Apply"));
  }
  auto arkit = VmcBundles(FrameWith(VmcNameSet::kArkit, true));
  ASSERT_TRUE(arkit.ok());
  ASSERT_GE(arkit->size(), 2u);
  for (const std::string& s : *arkit) EXPECT_LE(s.size(), 1472u);
  EXPECT_EQ(arkit->front().find("/VMC/Ext/Blend/Apply"), std::string::npos);
  EXPECT_NE(arkit->back().find("/VMC/Ext/Blend/Apply"), std::string::npos);
  auto tiny = VmcBundles(FrameWith(VmcNameSet::kVrm0, true), 40);
  EXPECT_FALSE(tiny.ok());
}

TEST(VmcBundles, ALostFaceSendsTheRestingFace) {
  const VmcFrame lost = FrameWith(VmcNameSet::kVrm0, false);
  EXPECT_FALSE(lost.tracking);
  EXPECT_EQ(lost.head_quat, (std::array<float, 4>{0, 0, 0, 1}));
  ASSERT_EQ(lost.blend.size(), 16u);
  for (const auto& [name, v] : lost.blend) EXPECT_EQ(v, 0.f) << name;
  const VmcFrame seen = FrameWith(VmcNameSet::kVrm0, true);
  std::map<std::string, float> values(seen.blend.begin(), seen.blend.end());
  EXPECT_FLOAT_EQ(values["Joy"], 1.f);
  EXPECT_GT(values["A"], 0.3f);
}

TEST(VmcTarget, HostPortAndPortAlone) {
  VmcOptions o;
  ASSERT_TRUE(ParseVmcTarget("39540", &o).ok());
  EXPECT_EQ(o.host, "127.0.0.1");
  EXPECT_EQ(o.port, 39540);
  ASSERT_TRUE(ParseVmcTarget("localhost:39539", &o).ok());
  EXPECT_EQ(o.host, "localhost");
  for (const char* bad : {"", ":39539", "host:", "host:0", "host:65536", "host:12a", "x:999999"})
    EXPECT_FALSE(ParseVmcTarget(bad, &o).ok()) << bad;
  // IPv6 (liblo here sends IPv4 only) is refused when the option is read,
  // not at the first frame with liblo's "Address family not supported".
  for (const char* v6 : {"[::1]:39539", "::1:39539", "[fe80::1]:9000"}) {
    const Status s = ParseVmcTarget(v6, &o);
    ASSERT_FALSE(s.ok()) << v6;
    EXPECT_NE(s.error().message.find("over IPv4"), std::string::npos) << s.error().message;
  }
}

// oscdump on a free loopback port, its lines in a file.
class OscDump {
 public:
  OscDump() {
    std::mt19937 rng(static_cast<unsigned>(::getpid()));
    out_ = fs::temp_directory_path() / ("padface_oscdump_" + std::to_string(::getpid()) + ".txt");
    for (int attempt = 0; attempt < 20 && pid_ <= 0; ++attempt) {
      port_ = 40000 + static_cast<int>(rng() % 20000);
      pid_ = ::fork();
      if (pid_ == 0) {
        FILE* f = std::freopen(out_.c_str(), "w", stdout);
        (void)f;
        // (A liblo URL with a host asks for multicast; a port alone listens
        // on it. Everything in these tests is sent to 127.0.0.1 only.)
        const std::string port = std::to_string(port_);
        ::execlp("oscdump", "oscdump", "-L", port.c_str(), static_cast<char*>(nullptr));
        std::_Exit(127);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) pid_ = -1;  // exited: port taken or no oscdump
    }
  }
  ~OscDump() {
    Stop();
    std::error_code ec;
    fs::remove(out_, ec);
  }
  bool running() const { return pid_ > 0; }
  int port() const { return port_; }
  std::vector<std::string> Stop() {
    if (pid_ > 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last datagrams
      ::kill(pid_, SIGTERM);
      ::waitpid(pid_, nullptr, 0);
      pid_ = -1;
    }
    std::vector<std::string> lines;
    std::ifstream in(out_);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  fs::path out_;
};

TEST(VmcReceiver, OscdumpReceivesARecordingFrameByFrame) {
  if (std::system("command -v oscdump > /dev/null") != 0) GTEST_FAIL() << "oscdump (liblo-tools) is missing";
  OscDump dump;
  ASSERT_TRUE(dump.running()) << "oscdump did not start on a loopback port";
  const std::string clip = test::SourceRoot() + "/recordings/warped_astronaut.mp4";
  auto source = OpenRecording(clip);
  ASSERT_TRUE(source.ok()) << source.error().message;
  auto pipeline = FramePipeline::Create(PipelineOptions{}, DefaultPepFapTemplates(),
                                        DefaultPadPepModel(), false);
  ASSERT_TRUE(pipeline.ok());
  VmcOptions o;
  o.port = dump.port();
  o.paced = false;  // frames as fast as they come (the pacing has its own test below)
  auto sink = VmcSink::Open(o, DefaultVmcMapping(), nullptr);
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  // The values sent, to compare with what arrives.
  struct Recorder : FrameSink {
    Status Write(const Frame& f, const PipelineFrame& p) override {
      frames.push_back(VmcFrameOf(DefaultVmcMapping(), VmcNameSet::kVrm0, VmcShapes::kRaw, nullptr, f, p));
      return Status::Ok();
    }
    std::vector<VmcFrame> frames;
  } recorder;
  const RunStats run = RunPipeline(**source, *pipeline, {sink->get(), &recorder});
  ASSERT_FALSE(run.error) << run.error->message;
  ASSERT_GT(run.frames, 20);
  const VmcStats& stats = (*sink)->stats();
  EXPECT_EQ(stats.frames, run.frames);
  EXPECT_EQ(stats.bundles, run.frames);  // vrm0: one bundle a frame
  EXPECT_LE(stats.max_bundle_bytes, 1472u);
  const std::vector<std::string> lines = dump.Stop();

  // Every frame's messages, with OSC types, in the order sent.
  std::map<std::string, int> count;
  std::vector<std::string> joy_values;
  for (const std::string& line : lines) {
    std::istringstream in(line);
    std::string stamp, address, types;
    in >> stamp >> address >> types;
    ++count[address];
    if (address == "/VMC/Ext/OK") {
      EXPECT_EQ(types, "iiii") << line;
    } else if (address == "/VMC/Ext/T") {
      EXPECT_EQ(types, "f") << line;
    } else if (address == "/VMC/Ext/Root/Pos" || address == "/VMC/Ext/Bone/Pos") {
      EXPECT_EQ(types, "sfffffff") << line;
    }
    if (address == "/VMC/Ext/Blend/Val") {
      EXPECT_EQ(types, "sf") << line;
      std::string name;
      float value = -1;
      in >> name >> value;
      EXPECT_GE(value, 0.f);
      EXPECT_LE(value, 1.f);
      if (name == "\"Joy\"") joy_values.push_back(line.substr(line.rfind(' ') + 1));
    }
  }
  const int n = run.frames;
  EXPECT_EQ(count["/VMC/Ext/OK"], n);
  EXPECT_EQ(count["/VMC/Ext/T"], n);
  EXPECT_EQ(count["/VMC/Ext/Root/Pos"], n);
  EXPECT_EQ(count["/VMC/Ext/Bone/Pos"], 2 * n);
  EXPECT_EQ(count["/VMC/Ext/Blend/Val"], 16 * n);
  EXPECT_EQ(count["/VMC/Ext/Blend/Apply"], n);
  // The values that arrived are the values computed, frame by frame.
  ASSERT_EQ(joy_values.size(), recorder.frames.size());
  for (size_t i = 0; i < joy_values.size(); ++i) {
    float sent = -1;
    for (const auto& [name, v] : recorder.frames[i].blend)
      if (name == "Joy") sent = v;
    EXPECT_NEAR(std::stof(joy_values[i]), sent, 1e-5) << "frame " << i;
  }
  std::cout << "VMC vrm0 over loopback: " << n << " frames, " << stats.bytes / n
            << " bytes per frame (largest bundle " << stats.max_bundle_bytes << ")\n";
}

TEST(VmcReceiver, APacedSinkSendsAtTheClipsTimeStamps) {
  OscDump dump;
  ASSERT_TRUE(dump.running());
  VmcOptions o;
  o.port = dump.port();
  o.names = VmcNameSet::kArkit;
  auto sink = VmcSink::Open(o, DefaultVmcMapping(), nullptr);
  ASSERT_TRUE(sink.ok());
  PipelineFrame p;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 10; ++i) {
    Frame f;
    f.index = i;
    f.timestamp_s = 5.0 + i * 0.05;  // 20 fps from t = 5 s
    ASSERT_TRUE((*sink)->Write(f, p).ok());
  }
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(took, 0.44);  // 9 intervals of 50 ms
  const auto lines = dump.Stop();
  int apply = 0, values = 0;
  for (const std::string& l : lines) {
    apply += l.find("/VMC/Ext/Blend/Apply") != std::string::npos;
    values += l.find("/VMC/Ext/Blend/Val") != std::string::npos;
  }
  EXPECT_EQ(apply, 10);
  EXPECT_EQ(values, 52 * 10);
  EXPECT_GE((*sink)->stats().bundles, 20);
}

TEST(VmcReceiver, InLiveTheShapesFollowTheMode) {
  // The same frame shown in raw and in clean mode: the mouth's "A" comes from
  // the measured PEPs, then from those of the PAD (the window's avatar too).
  const PadPepModel& model = DefaultPadPepModel();
  Frame frame;
  PipelineFrame p;
  p.ok = true;
  p.analysis.has_peps = true;
  p.analysis.peps.value[PepId::k3_1] = 0.6;  // a wide-open mouth, measured
  p.estimate.pad = FindWord("sad")->pad;     // whose PEPs keep it nearly closed
  p.estimate.sigma = {0.1, 0.1, 0.1};
  std::map<std::string, std::vector<float>> a_values;
  for (LiveMode mode : {LiveMode::kRaw, LiveMode::kClean}) {
    OscDump dump;
    ASSERT_TRUE(dump.running());
    VmcOptions o;
    o.port = dump.port();
    o.paced = false;
    auto sink = VmcSink::Open(o, DefaultVmcMapping(), &model);
    ASSERT_TRUE(sink.ok());
    VmcLiveSink live(std::move(*sink), model);
    LiveSessionOptions so;
    so.mode = mode;
    const PuppetState puppet(so);
    LiveState state;
    state.puppet = &puppet;
    const LiveFrame f{frame, p, LiveClock::now()};
    ASSERT_TRUE(live.Show(state, &f).ok());
    ASSERT_TRUE(live.Show(state, nullptr).ok());  // a turn without a frame sends nothing
    EXPECT_EQ(live.sender().stats().frames, 1);
    for (const std::string& line : dump.Stop())
      if (line.find("\"A\"") != std::string::npos)
        a_values[LiveModeName(mode)].push_back(std::stof(line.substr(line.rfind(' ') + 1)));
  }
  ASSERT_EQ(a_values["raw"].size(), 1u);
  ASSERT_EQ(a_values["clean"].size(), 1u);
  const Peps clean = PadToPeps(model, FindWord("sad")->pad);
  EXPECT_NEAR(a_values["raw"][0], std::min(1.0, 1.1 * 0.6), 1e-5);
  EXPECT_NEAR(a_values["clean"][0],
              std::clamp(1.1 * clean[PepId::k3_1] + 0.8 * clean[PepId::k4_1], 0.0, 1.0), 1e-5);
  EXPECT_GT(a_values["raw"][0], a_values["clean"][0] + 0.2);
}

}  // namespace
}  // namespace padface::runtime
