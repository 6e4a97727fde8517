// One entry point per reader: feed it bytes, it parses them the way the
// reader parses a file. Used by the libFuzzer harnesses (fuzz/*_fuzz.cc,
// built with -DSWARMCAP_FUZZ=ON and clang) and by the regression test
// tests/fuzz_regression_test.cc, which replays every input kept under
// tests/data/fuzz/<reader>/ with the normal compiler.
//
// A reader may accept the input or reject it with InputError (a bad file)
// or UsageError; anything else escaping (another exception, a crash, a
// sanitizer report, a hang) is a bug.
//
// Readers that take only a path (the CSV readers, the take folder) get the
// bytes through a file in a per-process temporary folder.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "swarmcap/camera/calibration_io.h"
#include "swarmcap/camera/opencv_yaml.h"
#include "swarmcap/io/asf_amc.h"
#include "swarmcap/io/bvh.h"
#include "swarmcap/io/c3d.h"
#include "swarmcap/io/take.h"
#include "swarmcap/io/take_files.h"
#include "swarmcap/util/error.h"

namespace swarmcap::fuzz {

inline std::string Scratch() {
  static const std::string dir = [] {
    const auto p = std::filesystem::temp_directory_path() / ("swarmcap_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    return p.string();
  }();
  return dir;
}

inline std::string WriteScratch(const std::string& name, const std::string& bytes) {
  const std::string path = Scratch() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return path;
}

// A valid 2-camera calibration and subject for the take-folder target.
inline const char* kTakeCameras = R"({"format": "swarmcap-cameras", "version": 1, "units": "metres", "cameras": [
 {"name": "cam00", "width": 704, "height": 576, "K": [600, 0, 352, 0, 600, 288, 0, 0, 1],
  "dist": [0, 0, 0, 0, 0], "R": [1, 0, 0, 0, 1, 0, 0, 0, 1], "t": [0, -1, 4]},
 {"name": "cam01", "width": 704, "height": 576, "K": [600, 0, 352, 0, 600, 288, 0, 0, 1],
  "dist": [0, 0, 0, 0, 0], "R": [0, 0, 1, 0, 1, 0, -1, 0, 0], "t": [0, -1, 4]}]}
)";
inline const char* kTakeSubject =
    "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation "
    "Xrotation\n\tJOINT Head\n\t{\n\t\tOFFSET 0 1.7 0\n\t\tCHANNELS 3 Zrotation Yrotation Xrotation\n\t\tEnd "
    "Site\n\t\t{\n\t\t\tOFFSET 0 0.1 0\n\t\t}\n\t}\n}\nMOTION\nFrames: 1\nFrame Time: 0.04\n0 1 0 0 0 0 0 0 0\n";
inline const char* kTakeJson =
    R"({"format": "swarmcap-take", "version": 1, "units": "metres", "fps": 25, "frames": 3, "views": ["cam00", "cam01"]})";
inline const char* kTakeDetections = "frame,view,u,v\n0,0,352,288\n";

struct Target {
  const char* name;  // the folder under tests/data/fuzz/ and the harness name
  void (*run)(const std::string& bytes);
};

inline void RunBvh(const std::string& b) { ParseBvh(b, "fuzz.bvh"); }
inline void RunAsf(const std::string& b) { ParseAsf(b, "fuzz.asf"); }
// AMC needs a skeleton: a fixed ASF with every kind of bone.
inline void RunAmc(const std::string& b) {
  static const char* kAsf =
      ":version 1.10\n:name f\n:units\n  mass 1.0\n  length 1\n  angle deg\n:root\n   order TX TY TZ RX RY RZ\n"
      "   axis XYZ\n   position 0 0 0\n   orientation 0 0 0\n:bonedata\n  begin\n     id 1\n     name a\n"
      "     direction 0 1 0\n     length 1\n     axis 0 0 30  XYZ\n    dof rx ry rz\n    limits (-160.0 20.0)\n"
      "           (-70.0 70.0)\n           (-60.0 70.0)\n  end\n  begin\n     id 2\n     name b\n"
      "     direction 1 0 0\n     length 1\n     axis 0 0 0  XYZ\n    dof rz\n  end\n  begin\n     id 3\n"
      "     name c\n     direction 1 0 0\n     length 1\n     axis 0 0 0  XYZ\n  end\n  end\n:hierarchy\n"
      "  begin\n    root a\n    a b c\n  end\n";
  static const AsfInfo info = [] {
    AsfInfo i;
    ParseAsf(kAsf, "fuzz.asf", {}, &i);
    return i;
  }();
  static const Skeleton skeleton = ParseAsf(kAsf, "fuzz.asf");
  ParseAmc(b, "fuzz.amc", skeleton, info);
}
inline void RunCamerasJson(const std::string& b) { ParseCamerasJson(b, "cameras.json"); }
inline void RunToml(const std::string& b) { ParsePose2SimToml(b, "calib.toml"); }
inline void RunQca(const std::string& b) { ParseQualisysQca(b, "calib.qca.txt"); }
// The OpenCV YAML subset, and the EasyMocap pair built on it: the input is
// split at the first "\n---8<---\n" into intri and extri (no marker: the
// same text for both).
inline void RunOpenCvYaml(const std::string& b) {
  const std::string marker = "\n---8<---\n";
  const size_t at = b.find(marker);
  const std::string intri = at == std::string::npos ? b : b.substr(0, at);
  const std::string extri = at == std::string::npos ? b : b.substr(at + marker.size());
  try {
    ParseOpenCvYaml(intri, "intri.yml");
  } catch (const InputError&) {
  }
  ParseEasyMocapCalibration(intri, "intri.yml", extri, "extri.yml");
}
inline void RunDetectionsCsv(const std::string& b) {
  ReadDetectionsCsv(WriteScratch("detections.csv", b), 100, 4);
}
inline void RunTruthCsv(const std::string& b) { ReadMarkerCsv(WriteScratch("truth.csv", b), 100); }
// take.json in an otherwise valid take folder.
inline void RunTakeJson(const std::string& b) {
  static const std::string dir = [] {
    const std::string d = Scratch() + "/take";
    std::filesystem::create_directories(d);
    std::ofstream(d + "/cameras.json") << kTakeCameras;
    std::ofstream(d + "/subject.bvh") << kTakeSubject;
    std::ofstream(d + "/detections.csv") << kTakeDetections;
    return d;
  }();
  {
    std::ofstream out(dir + "/take.json", std::ios::binary | std::ios::trunc);
    out.write(b.data(), static_cast<std::streamsize>(b.size()));
  }
  ReadTake(dir);
}

inline void RunC3d(const std::string& b) { ParseC3d(b, "fuzz.c3d"); }

// Every reader.
inline const std::vector<Target>& Targets() {
  static const std::vector<Target> targets = {
      {"bvh", RunBvh},
      {"asf", RunAsf},
      {"amc", RunAmc},
      {"take_json", RunTakeJson},
      {"cameras_json", RunCamerasJson},
      {"detections_csv", RunDetectionsCsv},
      {"truth_csv", RunTruthCsv},
      {"opencv_yaml", RunOpenCvYaml},
      {"toml", RunToml},
      {"qca", RunQca},
      {"c3d", RunC3d},
  };
  return targets;
}

inline const Target& FindTarget(const std::string& name) {
  for (const Target& t : Targets()) {
    if (name == t.name) return t;
  }
  SWARMCAP_CHECK_MSG(false, "no fuzz target " + name);
  return Targets().front();
}

// Runs one input; only InputError and UsageError are expected.
inline void RunOne(const Target& target, const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  try {
    target.run(bytes);
  } catch (const InputError&) {
  } catch (const UsageError&) {
  }
}

}  // namespace swarmcap::fuzz
