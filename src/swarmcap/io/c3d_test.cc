#include "swarmcap/io/c3d.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"
#include "tests/testing.h"

namespace swarmcap {
namespace {

namespace fs = std::filesystem;

// A small trial: 5 frames of 3 points (two with a subject prefix), a gap,
// an all-zero sample, residuals and camera masks, two events. Coordinates
// are multiples of 0.5 so that int16 at scale 0.5 holds them exactly.
C3dData MakeSample(int num_points = 3, int num_frames = 5) {
  C3dData c;
  c.path = "sample.c3d";
  c.rate_hz = 120.0;
  c.point_scale = -0.5;
  c.units = "mm";
  c.first_frame = 11;
  c.num_frames = num_frames;
  c.num_points = num_points;
  for (int p = 0; p < num_points; ++p) {
    c.labels.push_back(p == 0 ? "Nick01:LFHD" : p == 1 ? "Nick01:RFHD" : "*" + std::to_string(100 + p));
    c.descriptions.push_back(p == 0 ? "left front head" : "");
  }
  c.subjects = {"Nick01"};
  if (num_points > 2) c.model_outputs["ANGLES"] = {c.labels[2]};
  c.AllocateSamples();
  for (int f = 0; f < num_frames; ++f) {
    for (int p = 0; p < num_points; ++p) {
      const size_t s = c.Index(f, p);
      c.xyz[3 * s] = static_cast<float>(0.5 * (100 * p + 7 * f + 1));
      c.xyz[3 * s + 1] = static_cast<float>(-0.5 * (30 * p + f + 3));
      c.xyz[3 * s + 2] = static_cast<float>(1500.0 + 0.5 * f);
      c.residual[s] = static_cast<float>(0.5 * ((f + p) % 5));
      c.camera_mask[s] = static_cast<std::uint8_t>((f * 13 + p * 7) & 0x7f);
    }
  }
  if (num_frames > 2) c.SetMissing(2, 1);  // a gap
  c.events = {{"Foot Strike", "Left", "", 0.05}, {"Foot Off", "Right", "toe off", 0.1}};
  for (auto& e : c.events) e.time_s = static_cast<float>(e.time_s);  // float precision, as read
  return c;
}

void ExpectSameTrajectories(const C3dData& a, const C3dData& b) {
  EXPECT_EQ(a.num_frames, b.num_frames);
  EXPECT_EQ(a.num_points, b.num_points);
  EXPECT_EQ(a.first_frame, b.first_frame);
  EXPECT_EQ(a.rate_hz, b.rate_hz);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.descriptions, b.descriptions);
  EXPECT_EQ(a.subjects, b.subjects);
  EXPECT_EQ(a.model_outputs, b.model_outputs);
  ASSERT_EQ(a.xyz.size(), b.xyz.size());
  size_t bad = 0;
  for (size_t i = 0; i < a.xyz.size(); ++i) bad += a.xyz[i] != b.xyz[i];
  EXPECT_EQ(bad, 0u) << "coordinates differ";
  EXPECT_EQ(a.residual, b.residual);
  EXPECT_EQ(a.camera_mask, b.camera_mask);
  ASSERT_EQ(a.events.size(), b.events.size());
  for (size_t i = 0; i < a.events.size(); ++i) {
    EXPECT_EQ(a.events[i].label, b.events[i].label);
    EXPECT_EQ(a.events[i].context, b.events[i].context);
    EXPECT_EQ(a.events[i].description, b.events[i].description);
    EXPECT_EQ(a.events[i].time_s, b.events[i].time_s);
  }
}

struct Format {
  C3dProcessor processor;
  C3dSampleType sample;
  const char* file;  // in tests/data/c3d
};
const Format kFormats[] = {
    {C3dProcessor::kIntel, C3dSampleType::kFloat, "intel_float.c3d"},
    {C3dProcessor::kIntel, C3dSampleType::kInt16, "intel_int16.c3d"},
    {C3dProcessor::kDec, C3dSampleType::kFloat, "dec_float.c3d"},
    {C3dProcessor::kDec, C3dSampleType::kInt16, "dec_int16.c3d"},
    {C3dProcessor::kMips, C3dSampleType::kFloat, "mips_float.c3d"},
    {C3dProcessor::kMips, C3dSampleType::kInt16, "mips_int16.c3d"},
};

std::string TmpPath(const std::string& name) {
  return (fs::temp_directory_path() / ("swarmcap_c3d_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(C3d, EveryFormatRoundTrips) {
  const C3dData c = MakeSample();
  for (const Format& f : kFormats) {
    SCOPED_TRACE(f.file);
    const std::string bytes = C3dToBytes(c, {f.processor, f.sample});
    const C3dData r = ParseC3d(bytes, f.file);
    EXPECT_EQ(r.processor, f.processor);
    EXPECT_EQ(r.sample_type, f.sample);
    EXPECT_EQ(r.point_scale, f.sample == C3dSampleType::kFloat ? -0.5 : 0.5);
    ExpectSameTrajectories(c, r);
    EXPECT_TRUE(r.Missing(2, 1));
    EXPECT_FALSE(r.Missing(2, 0));
  }
}

// The committed files were written by an earlier build of the writer
// (SWARMCAP_WRITE_TEST_DATA=1 rewrites them): the reader must still read
// them, whatever the writer does now.
TEST(C3d, CommittedFilesOfEveryFormatRead) {
  const C3dData c = MakeSample();
  for (const Format& f : kFormats) {
    SCOPED_TRACE(f.file);
    const std::string path = testing::TestData(std::string("c3d/") + f.file);
    if (std::getenv("SWARMCAP_WRITE_TEST_DATA")) WriteC3d(c, path, {f.processor, f.sample});
    const C3dData r = ReadC3d(path);
    EXPECT_EQ(r.processor, f.processor);
    EXPECT_EQ(r.sample_type, f.sample);
    ExpectSameTrajectories(c, r);
  }
}

// DEC floats are VAX F: 1.0 is stored as bytes 80 40 00 00, -2.5 as 20 c1 00 00.
TEST(C3d, DecFloatBytesAreVaxF) {
  C3dData c;
  c.rate_hz = 100;
  c.num_frames = 1;
  c.num_points = 1;
  c.labels = {"A"};
  c.AllocateSamples();
  c.xyz = {1.0f, -2.5f, 0.0f};
  c.residual = {0.0f};
  const std::string b = C3dToBytes(c, {C3dProcessor::kDec, C3dSampleType::kFloat});
  const size_t data_block = static_cast<unsigned char>(b[16]) | static_cast<unsigned char>(b[17]) << 8;
  const size_t at = (data_block - 1) * 512;
  ASSERT_GE(b.size(), at + 16);
  const unsigned char expect[8] = {0x80, 0x40, 0x00, 0x00, 0x20, 0xc1, 0x00, 0x00};
  for (int k = 0; k < 8; ++k) EXPECT_EQ(static_cast<unsigned char>(b[at + k]), expect[k]) << k;
  EXPECT_EQ(static_cast<unsigned char>(b[512 + 3]), 85);  // processor byte: DEC
  // The header rate is a DEC float too: 100 = 0.78125 x 2^7 -> exponent 135.
  const C3dData r = ParseC3d(b, "dec.c3d");
  EXPECT_EQ(r.rate_hz, 100.0);
  // z = 0 with residual 0 has all-zero coordinates: missing (a writer's convention).
  EXPECT_FALSE(r.Missing(0, 0));
}

TEST(C3d, AllZeroCoordinatesAreMissing) {
  C3dData c = MakeSample();
  const size_t s = c.Index(1, 0);
  c.xyz[3 * s] = c.xyz[3 * s + 1] = c.xyz[3 * s + 2] = 0.0f;
  c.residual[s] = 1.0f;  // a valid residual word, but no position
  const C3dData r = ParseC3d(C3dToBytes(c), "zero.c3d");
  EXPECT_TRUE(r.Missing(1, 0));
  EXPECT_EQ(r.residual[s], -1.0f);
  EXPECT_EQ(r.camera_mask[s], 0);
}

TEST(C3d, LabelsPast255UseLabels2) {
  const C3dData c = MakeSample(300, 2);
  const std::string bytes = C3dToBytes(c);
  EXPECT_NE(bytes.find("LABELS2"), std::string::npos);
  EXPECT_NE(bytes.find("DESCRIPTIONS2"), std::string::npos);
  const C3dData r = ParseC3d(bytes, "many.c3d");
  ASSERT_EQ(r.labels.size(), 300u);
  EXPECT_EQ(r.labels[299], "*399");
  ExpectSameTrajectories(c, r);
  const std::string path = testing::TestData("c3d/labels2.c3d");
  if (std::getenv("SWARMCAP_WRITE_TEST_DATA")) WriteC3d(c, path);
  ExpectSameTrajectories(c, ReadC3d(path));
}

TEST(C3d, SubjectPrefixesAndPointKinds) {
  EXPECT_EQ(StripSubjectPrefix("Nick01:LFHD"), "LFHD");
  EXPECT_EQ(SubjectPrefix("Nick01:LFHD"), "Nick01");
  EXPECT_EQ(StripSubjectPrefix("LFHD"), "LFHD");
  EXPECT_EQ(SubjectPrefix("LFHD"), "");
  EXPECT_TRUE(IsUnlabelledPoint("*115"));
  EXPECT_TRUE(IsUnlabelledPoint(""));
  EXPECT_FALSE(IsUnlabelledPoint("*A"));
  EXPECT_FALSE(IsUnlabelledPoint("C7"));
  C3dData c;
  c.labels = {"LFHD", "PELO", "PELA", "PELL", "PELP", "LHipAngles", "*3", "LTOO"};
  c.model_outputs["ANGLES"] = {"LHipAngles"};
  const auto k = ClassifyPoints(c);
  EXPECT_EQ(k[0], C3dPointKind::kMarker);
  for (int i = 1; i <= 4; ++i) EXPECT_EQ(k[i], C3dPointKind::kSegmentAxis) << i;
  EXPECT_EQ(k[5], C3dPointKind::kModelOutput);
  EXPECT_EQ(k[6], C3dPointKind::kUnlabelled);
  EXPECT_EQ(k[7], C3dPointKind::kMarker);  // no LTOA/LTOL/LTOP: a marker
}

std::string ExpectInputError(const std::string& bytes, const std::string& name) {
  try {
    ParseC3d(bytes, name);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    return e.what();
  }
  ADD_FAILURE() << name << ": no InputError";
  return "";
}

void PutU16(std::string* b, size_t at, int v) {
  (*b)[at] = static_cast<char>(v & 0xff);
  (*b)[at + 1] = static_cast<char>((v >> 8) & 0xff);
}

TEST(C3d, BrokenFilesNameFileAndOffsetOrParameter) {
  const std::string good = C3dToBytes(MakeSample());
  EXPECT_NE(ExpectInputError(good.substr(0, 100), "short.c3d").find("byte 0"), std::string::npos);
  EXPECT_NE(ExpectInputError(good.substr(0, good.size() - 512), "truncated.c3d").find("data section"),
            std::string::npos);
  std::string b = good;
  b[1] = 0x12;
  EXPECT_NE(ExpectInputError(b, "notc3d.c3d").find("byte 1"), std::string::npos);
  b = good;
  b[512 + 3] = 99;
  EXPECT_NE(ExpectInputError(b, "proc.c3d").find("processor"), std::string::npos);
  b = good;
  b[0] = 40;  // parameter block past the end
  EXPECT_NE(ExpectInputError(b, "params.c3d").find("byte"), std::string::npos);
  // A hostile header: 65535 points x 65535 frames in a small file must be
  // refused before anything is allocated.
  b = good;
  PutU16(&b, 2, 65535);
  EXPECT_NE(ExpectInputError(b, "points.c3d").find("POINT:USED"), std::string::npos);
  // TRIAL:ACTUAL_END_FIELD claiming 4 billion frames.
  b = good;
  const size_t end_field = b.find("ACTUAL_END_FIELD");
  ASSERT_NE(end_field, std::string::npos);
  PutU16(&b, end_field + 16 + 2 + 2 + 1 + 2, 0xffff);  // the high word
  EXPECT_NE(ExpectInputError(b, "huge.c3d").find("byte"), std::string::npos);
  PutU16(&b, end_field + 16 + 2 + 2 + 1 + 2, 0x0100);  // 16.7 million frames: refused by size
  EXPECT_NE(ExpectInputError(b, "big.c3d").find("data section"), std::string::npos);
  // POINT:RATE 0: the parameter is named.
  C3dData c = MakeSample();
  std::string z = C3dToBytes(c);
  const size_t rate_at = z.find("RATE");
  ASSERT_NE(rate_at, std::string::npos);
  // RATE record: name, 2-byte offset, type, ndims, then the float.
  for (int k = 0; k < 4; ++k) z[rate_at + 4 + 2 + 2 + k] = 0;
  EXPECT_NE(ExpectInputError(z, "rate.c3d").find("POINT:RATE"), std::string::npos);
  // A parameter whose dimensions claim more data than its record holds.
  z = C3dToBytes(c);
  const size_t labels_at = z.find("LABELS");
  z[labels_at + 6 + 2 + 2 + 1] = static_cast<char>(250);  // second dimension: 250 labels
  EXPECT_NE(ExpectInputError(z, "dims.c3d").find("byte"), std::string::npos);
  // The committed broken file: a header that claims 60000 frames.
  const std::string path = testing::TestData("c3d/broken_frames.c3d");
  if (std::getenv("SWARMCAP_WRITE_TEST_DATA")) {
    std::string h = good;
    PutU16(&h, 8, 60010);
    const size_t trial = h.find("ACTUAL_END_FIELD");
    PutU16(&h, trial + 16 + 2 + 2 + 1, 60010);
    WriteFileAtomically(path, h);
  }
  try {
    ReadC3d(path);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken_frames.c3d: byte"), std::string::npos) << e.what();
  }
}

// Random corruption of a valid file gives a result or an InputError, never
// a crash, a hang or a huge allocation.
TEST(C3d, CorruptedBytesNeverCrash) {
  const std::string good = C3dToBytes(MakeSample(20, 30));
  std::mt19937 rng(7);
  int errors = 0;
  for (int trial = 0; trial < 400; ++trial) {
    std::string b = good;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < flips; ++k) {
      const size_t at = rng() % std::min<size_t>(b.size(), 2048);  // header and parameters
      b[at] = static_cast<char>(rng() & 0xff);
    }
    try {
      const C3dData r = ParseC3d(b, "fuzz.c3d");
      EXPECT_EQ(r.xyz.size(), 3 * r.residual.size());
    } catch (const InputError&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 0);
}

TEST(C3d, WriterRejectsWhatItCannotWrite) {
  C3dData c = MakeSample();
  c.labels.pop_back();
  EXPECT_THROW(C3dToBytes(c), InputError);
  c = MakeSample();
  c.labels[0] = std::string(300, 'x');
  EXPECT_THROW(C3dToBytes(c), InputError);
  c = MakeSample();
  c.xyz[0] = 1e6f;  // beyond int16 at scale 0.5
  EXPECT_THROW(C3dToBytes(c, {C3dProcessor::kIntel, C3dSampleType::kInt16}), InputError);
  EXPECT_NO_THROW(C3dToBytes(c));
}

TEST(C3d, SwarmcapWrittenFilesAreRecognised) {
  const std::string path = TmpPath("mine.c3d");
  WriteC3d(MakeSample(), path);
  EXPECT_TRUE(IsSwarmcapC3d(path));
  WriteFileAtomically(path, "not a c3d");
  EXPECT_FALSE(IsSwarmcapC3d(path));
  fs::remove(path);
  EXPECT_FALSE(IsSwarmcapC3d(path));
}

// ---- the shared real recordings (SOURCES.md of ../shared/data/markers)

struct RealFile {
  const char* name;
  int frames, first_frame, points, markers;
  double missing_pct;  // over all points
  const char* subject;
};
const RealFile kRealFiles[] = {
    {"pycgm_walk_movement_trial.c3d", 323, 695, 239, 39, 3.5, "Test"},
    {"nimble_squat.c3d", 2539, 1, 53, 53, 1.7, "SehoonVSK35"},
    {"cmu_s02_punch_t05.c3d", 1854, 1, 41, 41, 0.0, "TakeoMonday"},
};

double MissingPct(const C3dData& c) {
  size_t m = 0;
  for (float r : c.residual) m += r < 0.0f;
  return c.residual.empty() ? 0.0 : 100.0 * static_cast<double>(m) / static_cast<double>(c.residual.size());
}

TEST(C3dReal, SharedFilesReadAsSourcesSays) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  for (const RealFile& f : kRealFiles) {
    SCOPED_TRACE(f.name);
    const C3dData c = ReadC3d(dir + "/" + f.name);
    EXPECT_EQ(c.num_frames, f.frames);
    EXPECT_EQ(c.first_frame, f.first_frame);
    EXPECT_EQ(c.rate_hz, 120.0);
    EXPECT_EQ(c.units, "mm");
    EXPECT_EQ(c.num_points, f.points);
    int markers = 0;
    for (C3dPointKind k : ClassifyPoints(c)) markers += k == C3dPointKind::kMarker;
    EXPECT_EQ(markers, f.markers);
    EXPECT_NEAR(MissingPct(c), f.missing_pct, 0.05);
    ASSERT_EQ(c.subjects.size(), 1u);
    EXPECT_EQ(c.subjects[0], f.subject);
    EXPECT_EQ(c.processor, C3dProcessor::kIntel);
    EXPECT_EQ(c.sample_type, C3dSampleType::kFloat);
  }
}

TEST(C3dReal, WalkHasAnalogAndPrefixlessLabels) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  const C3dData c = ReadC3d(dir + "/pycgm_walk_movement_trial.c3d");
  EXPECT_EQ(c.analog_channels, 69);
  EXPECT_EQ(c.analog_rate_hz, 1080.0);
  EXPECT_EQ(c.analog_values_per_frame, 69 * 9);
  EXPECT_EQ(c.labels[0], "LBHD");
  // The unlabelled reconstructions *115..*156 are the ones with gaps.
  const auto kinds = ClassifyPoints(c);
  size_t missing_marker = 0;
  for (int f = 0; f < c.num_frames; ++f) {
    for (int p = 0; p < c.num_points; ++p) missing_marker += kinds[p] == C3dPointKind::kMarker && c.Missing(f, p);
  }
  EXPECT_EQ(missing_marker, 0u);  // the lab filled the labelled markers
  // Vicon's own export of the model outputs (the CSV beside the trial) has
  // the same centre of mass in every frame.
  const std::vector<std::string> csv = SplitLines(ReadFileToString(dir + "/pycgm_walk_movement_trial_vicon_model_outputs.csv"));
  ASSERT_GT(csv.size(), 10u);
  const auto names = SplitDelimited(csv[2], ',');
  size_t col = 0;
  while (col < names.size() && names[col] != "Test:CentreOfMass") ++col;
  ASSERT_LT(col, names.size());
  int com = -1;
  for (int p = 0; p < c.num_points; ++p) com = c.labels[p] == "CentreOfMass" ? p : com;
  ASSERT_GE(com, 0);
  int compared = 0;
  for (size_t line = 5; line < csv.size(); ++line) {
    const auto row = SplitDelimited(csv[line], ',');
    if (row.size() <= col + 2 || row[0].empty()) break;
    const int f = static_cast<int>(ParseInt(row[0], {})) - c.first_frame;
    ASSERT_GE(f, 0);
    ASSERT_LT(f, c.num_frames);
    for (int k = 0; k < 3; ++k) {
      const double v = ParseDouble(row[col + static_cast<size_t>(k)], {});
      EXPECT_NEAR(c.xyz[3 * c.Index(f, com) + static_cast<size_t>(k)], v, 1e-3 * std::max(1.0, std::abs(v)));
    }
    ++compared;
  }
  EXPECT_EQ(compared, c.num_frames);
}

TEST(C3dReal, CmuRecordsCameraMasksAndSquatPrefixes) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  const C3dData cmu = ReadC3d(dir + "/cmu_s02_punch_t05.c3d");
  size_t with_mask = 0;
  for (auto m : cmu.camera_mask) with_mask += m != 0;
  EXPECT_GT(with_mask, cmu.camera_mask.size() / 2);
  const C3dData squat = ReadC3d(dir + "/nimble_squat.c3d");
  EXPECT_EQ(squat.labels[1], "SehoonVSK35:LFHD");
  EXPECT_EQ(StripSubjectPrefix(squat.labels[1]), "LFHD");
}

TEST(C3dReal, SharedFilesRoundTripExactly) {
  SWARMCAP_REQUIRE_SHARED_MARKERS(dir);
  for (const RealFile& f : kRealFiles) {
    SCOPED_TRACE(f.name);
    const C3dData a = ReadC3d(dir + "/" + f.name);
    const std::string path = TmpPath(f.name);
    WriteC3d(a, path);
    const C3dData b = ReadC3d(path);
    ExpectSameTrajectories(a, b);
    EXPECT_EQ(a.model_outputs, b.model_outputs);
    const C3dData again = ParseC3d(C3dToBytes(b), "again");
    ExpectSameTrajectories(b, again);
    fs::remove(path);
  }
}

}  // namespace
}  // namespace swarmcap
