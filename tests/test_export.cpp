// `shearcell export`: the extended XYZ read back by a small reader of its own (counts, the comment
// line's keys, the cell, every row against run.h5), the 3D H5MD copy checked with the bare HDF5
// layer, the frame selection, the refusals, and the unit attributes of run.h5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli_helpers.h"
#include "src/core/errors.h"
#include "src/engine/run_file_units.h"
#include "src/io/frame_selection.h"
#include "src/io/h5md_writer.h"
#include "src/io/hdf5.h"

namespace shearcell {
namespace {

namespace fs = std::filesystem;

// --- an extended XYZ reader written for the test, sharing nothing with the writer ---------------

struct XyzFrame {
  std::map<std::string, std::string> keys;  // the comment line, quotes removed
  std::vector<std::vector<std::string>> rows;
};

// key=value pairs separated by blanks; a value in double quotes may hold blanks.
std::map<std::string, std::string> parse_comment(const std::string& line) {
  std::map<std::string, std::string> keys;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && line[i] == ' ') ++i;
    if (i >= line.size()) break;
    const std::size_t equals = line.find('=', i);
    if (equals == std::string::npos) {
      ADD_FAILURE() << "no '=' after position " << i << " in: " << line;
      break;
    }
    const std::string key = line.substr(i, equals - i);
    std::size_t end;
    std::string value;
    if (equals + 1 < line.size() && line[equals + 1] == '"') {
      end = line.find('"', equals + 2);
      if (end == std::string::npos) {
        ADD_FAILURE() << "unclosed quote in: " << line;
        break;
      }
      value = line.substr(equals + 2, end - equals - 2);
      ++end;
    } else {
      end = line.find(' ', equals + 1);
      if (end == std::string::npos) end = line.size();
      value = line.substr(equals + 1, end - equals - 1);
    }
    keys[key] = value;
    i = end;
  }
  return keys;
}

std::vector<std::string> split_blanks(const std::string& text) {
  std::istringstream stream(text);
  std::vector<std::string> words;
  for (std::string word; stream >> word;) words.push_back(word);
  return words;
}

std::vector<XyzFrame> read_xyz(const fs::path& path) {
  std::ifstream in(path);
  std::vector<XyzFrame> frames;
  for (std::string count_line; std::getline(in, count_line);) {
    const std::size_t count = std::stoul(count_line);
    std::string comment;
    if (!std::getline(in, comment)) {
      ADD_FAILURE() << "frame " << frames.size() << " has no comment line";
      break;
    }
    XyzFrame frame{parse_comment(comment), {}};
    for (std::size_t i = 0; i < count; ++i) {
      std::string row;
      if (!std::getline(in, row)) {
        ADD_FAILURE() << "frame " << frames.size() << " ends after " << i << " of " << count;
        return frames;
      }
      frame.rows.push_back(split_blanks(row));
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

double number(const std::string& text) {
  return std::strtod(text.c_str(), nullptr);
}

// --- helpers
// --------------------------------------------------------------------------------------

std::string quoted(const fs::path& p) {
  std::string text(1, '\'');
  text += p.string();
  text += '\'';
  return text;
}

// A small run of the quick scene with frames and a few vortex snapshots among them: 8 frames in
// 2 measured strains, 3 snapshots.
fs::path make_run(const fs::path& dir) {
  const fs::path out = dir / "run";
  const auto r =
      testing::shearcell("run '" SHEARCELL_SOURCE_DIR "/configs/quick.toml' --out " + quoted(out) +
                             " --quiet --set cell.height=10 --set flow.inertial_number=0.3"
                             " --set run.steady_strain=1.0 --set run.measure_strain=2.0"
                             " --set output.frame_interval=0.25 --set analysis.snapshots=3",
                         dir);
  EXPECT_EQ(r.status, 0) << r.err;
  return out;
}

// A run.h5 of 3 grains and `frames` frames written directly (for the refusals and selections).
fs::path make_small_run_file(const fs::path& dir, int frames) {
  fs::create_directories(dir);
  const std::vector<double> diameters = {1.0, 0.8, 1.2};
  io::H5mdWriter writer = io::H5mdWriter::create(dir / "run.h5", 3, diameters, "test");
  for (int k = 0; k < frames; ++k) {
    const double edges[2][2] = {{5.0, 0.0}, {0.5 * k, 4.0}};
    const std::vector<double> x = {1.0 + k, 2.0, 3.0}, y = {0.5, 1.5, 2.5 + k}, v = {0.1, 0.2, 0.3};
    writer.append_frame(100 * k, 0.25 * k, edges, x, y, v, v, v);
  }
  writer.close();
  return dir;
}

std::string unit_of(const h5::File& file, const std::string& path) {
  const h5::Dataset dataset = h5::open_dataset(file, path);
  return h5::has_attribute(dataset, "unit") ? h5::read_string_attribute(dataset, "unit") : "";
}

// --- tests ------------------------------------------------------------------------------------

TEST(Export, XyzAndH5md3dHoldTheRunFilesFrames) {
  const auto dir = testing::fresh_directory("export");
  const testing::RemoveOnExit cleanup(dir);
  const fs::path run = make_run(dir);
  ASSERT_FALSE(::testing::Test::HasFailure());

  const io::H5mdReader reader(run / "run.h5");
  const std::int64_t grains = reader.grain_count();
  const std::vector<double> diameters = reader.diameters();
  ASSERT_EQ(reader.frame_count(), 8);
  const io::H5mdArray label_steps = reader.read_analysis_array("vortices/label_steps");
  const std::vector<std::int64_t> labels = reader.read_analysis_integers("vortices/labels");
  ASSERT_EQ(label_steps.data.size(), 3u);
  const auto labels_at = [&](std::int64_t step) -> const std::int64_t* {
    for (std::size_t s = 0; s < label_steps.data.size(); ++s)
      if (static_cast<std::int64_t>(label_steps.data[s]) == step)
        return labels.data() + s * static_cast<std::size_t>(grains);
    return nullptr;
  };

  // Extended XYZ, every frame, at the default path.
  auto r = testing::shearcell("export " + quoted(run) + " --format xyz", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<XyzFrame> xyz = read_xyz(run / "trajectory.xyz");
  ASSERT_EQ(xyz.size(), 8u);
  int snapshot_frames = 0, labelled_grains = 0;
  for (std::size_t k = 0; k < xyz.size(); ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    const io::H5mdFrame frame = reader.read_frame(static_cast<std::int64_t>(k));
    const XyzFrame& f = xyz[k];
    EXPECT_EQ(f.keys.at("Properties"), "id:I:1:pos:R:2:radius:R:1:velo:R:2:vortex:I:1");
    EXPECT_EQ(f.keys.at("pbc"), "T T F");
    EXPECT_EQ(std::stoll(f.keys.at("Step")), frame.step);
    EXPECT_EQ(number(f.keys.at("Time")), frame.time);
    const std::vector<std::string> cell = split_blanks(f.keys.at("Lattice"));
    ASSERT_EQ(cell.size(), 9u);
    const double expected_cell[9] = {
        frame.edges[0][0], 0, 0, frame.edges[1][0], frame.edges[1][1], 0, 0, 0, 1};
    for (int c = 0; c < 9; ++c) EXPECT_EQ(number(cell[c]), expected_cell[c]) << "Lattice " << c;
    ASSERT_EQ(f.rows.size(), static_cast<std::size_t>(grains));
    const std::int64_t* vortex = labels_at(frame.step);
    EXPECT_EQ(f.keys.at("VortexSnapshot"), vortex ? "T" : "F");
    snapshot_frames += vortex ? 1 : 0;
    for (std::size_t i = 0; i < f.rows.size(); ++i) {
      const auto& row = f.rows[i];
      ASSERT_EQ(row.size(), 7u) << "grain " << i;
      EXPECT_EQ(std::stoll(row[0]), static_cast<std::int64_t>(i));
      // Shortest round-trip text: the doubles come back bit for bit.
      EXPECT_EQ(number(row[1]), frame.x[i]);
      EXPECT_EQ(number(row[2]), frame.y[i]);
      EXPECT_EQ(number(row[3]), 0.5 * diameters[i]);
      EXPECT_EQ(number(row[4]), frame.vx[i]);
      EXPECT_EQ(number(row[5]), frame.vy[i]);
      const std::int64_t label = std::stoll(row[6]);
      EXPECT_EQ(label, vortex ? vortex[i] : -1) << "grain " << i;
      labelled_grains += label >= 0 ? 1 : 0;
    }
  }
  // Snapshots are a subset of the frames, and some grains are in vortices: the label column is
  // tested on both kinds of frame and on real labels.
  EXPECT_EQ(snapshot_frames, 3);
  EXPECT_GT(labelled_grains, 0);

  // An existing --out is refused and left as it was.
  const std::string before = testing::read_text(run / "trajectory.xyz");
  r = testing::shearcell("export " + quoted(run) + " --format xyz --frames 0", dir);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
  EXPECT_EQ(testing::read_text(run / "trajectory.xyz"), before);

  // The 3D H5MD copy of frames 1, 4, 7.
  const fs::path copy = dir / "copy.h5md";
  r = testing::shearcell(
      "export " + quoted(run) + " --format h5md3d --frames 1::3 --out " + quoted(copy), dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const h5::File file = h5::open_file(copy, h5::Access::kReadOnly);
  const h5::Group box = h5::open_group(file, "particles/trajectory/box");
  EXPECT_EQ(h5::read_int64_attribute(box, "dimension"), 3);
  const auto n = static_cast<hsize_t>(grains);
  const auto read_series = [&](const std::string& name, std::vector<hsize_t> shape) {
    const h5::Dataset value = h5::open_dataset(file, "particles/trajectory/" + name + "/value");
    EXPECT_EQ(h5::shape_of(value), shape) << name;
    return h5::read_all<double>(value);
  };
  const std::vector<double> edges = read_series("box/edges", {3, 3, 3});
  const std::vector<double> position = read_series("position", {3, n, 3});
  const std::vector<double> velocity = read_series("velocity", {3, n, 3});
  const std::vector<double> omega = read_series("angular_velocity", {3, n, 3});
  const std::vector<double> vortex = read_series("vortex_label", {3, n});
  const std::vector<std::int64_t> steps =
      h5::read_all<std::int64_t>(h5::open_dataset(file, "particles/trajectory/position/step"));
  ASSERT_EQ(steps.size(), 3u);
  for (std::size_t t = 0; t < 3; ++t) {
    SCOPED_TRACE("copy row " + std::to_string(t));
    const io::H5mdFrame frame = reader.read_frame(static_cast<std::int64_t>(1 + 3 * t));
    EXPECT_EQ(steps[t], frame.step);
    const double expected_cell[9] = {
        frame.edges[0][0], 0, 0, frame.edges[1][0], frame.edges[1][1], 0, 0, 0, 1};
    for (int c = 0; c < 9; ++c) EXPECT_EQ(edges[9 * t + c], expected_cell[c]) << "edge " << c;
    const std::int64_t* labels_here = labels_at(frame.step);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at = 3 * (t * n + i);
      ASSERT_EQ(position[at], frame.x[i]);
      ASSERT_EQ(position[at + 1], frame.y[i]);
      ASSERT_EQ(position[at + 2], 0.0);
      ASSERT_EQ(velocity[at], frame.vx[i]);
      ASSERT_EQ(velocity[at + 1], frame.vy[i]);
      ASSERT_EQ(velocity[at + 2], 0.0);
      ASSERT_EQ(omega[at], 0.0);
      ASSERT_EQ(omega[at + 2], frame.omega[i]);
      ASSERT_EQ(vortex[t * n + i], labels_here ? labels_here[i] : -1);
    }
  }
  EXPECT_EQ(unit_of(file, "particles/trajectory/position/value"), "Angstrom");
  EXPECT_EQ(unit_of(file, "particles/trajectory/position/time"), "ps");
  EXPECT_EQ(unit_of(file, "particles/trajectory/velocity/value"), "Angstrom ps-1");
  EXPECT_EQ(unit_of(file, "particles/trajectory/box/edges/value"), "Angstrom");

  // run.h5's own unit attributes (the quick scene has the default diameter, density, pressure).
  const h5::File run_file = h5::open_file(run / "run.h5", h5::Access::kReadOnly);
  EXPECT_EQ(unit_of(run_file, "particles/grains/position/value"), "d");
  EXPECT_EQ(unit_of(run_file, "particles/grains/position/time"), "t_i");
  EXPECT_EQ(unit_of(run_file, "particles/grains/velocity/value"), "d t_i-1");
  EXPECT_EQ(unit_of(run_file, "particles/grains/angular_velocity/value"), "t_i-1");
  EXPECT_EQ(unit_of(run_file, "particles/grains/box/edges/value"), "d");
  EXPECT_EQ(unit_of(run_file, "particles/grains/diameter"), "d");
  EXPECT_EQ(unit_of(run_file, "observables/stress/value"), "P");
  EXPECT_EQ(unit_of(run_file, "observables/cell_height/value"), "d");
  EXPECT_EQ(unit_of(run_file, "observables/kinetic_energy/value"), "d2 P");
  EXPECT_EQ(unit_of(run_file, "observables/strain/time"), "t_i");
  EXPECT_EQ(unit_of(run_file, "observables/strain/value"), "");  // dimensionless
  EXPECT_EQ(unit_of(run_file, "observables/packing_fraction/value"), "");
  EXPECT_EQ(unit_of(run_file, "analysis/msd/lag_time"), "t_i");
  EXPECT_EQ(unit_of(run_file, "analysis/msd/value"), "d2");
  EXPECT_EQ(unit_of(run_file, "analysis/pair_correlation/r"), "d");
}

TEST(Export, UnitStringsCarryTheConfigsScale) {
  // Config units d = 2, t_i = 4, P = 0.5: a run.h5 length of 1 is half a mean diameter, a time of
  // 1 a quarter of t_i, a velocity of 1 is (1/2) / (1/4) = 2 d per t_i.
  const io::RunUnits units = run_file_units(UserUnits{2.0, 4.0, 0.5});
  EXPECT_EQ(units.length, "0.5 d");
  EXPECT_EQ(units.time, "0.25 t_i");
  EXPECT_EQ(units.velocity, "2 d t_i-1");
  EXPECT_EQ(units.angular_velocity, "4 t_i-1");
  EXPECT_EQ(units.observables.at("stress"), "2 P");
  EXPECT_EQ(units.observables.at("kinetic_energy"), "0.5 d2 P");
  const io::RunUnits unit_scales = run_file_units(UserUnits{});
  EXPECT_EQ(unit_scales.length, "d");
  EXPECT_EQ(unit_scales.observables.at("kinetic_energy"), "d2 P");
}

TEST(Export, FrameSpecsReadAsPythonSlices) {
  using V = std::vector<std::int64_t>;
  EXPECT_EQ(io::select_frames("", 4), (V{0, 1, 2, 3}));
  EXPECT_EQ(io::select_frames("2", 4), (V{2}));
  EXPECT_EQ(io::select_frames("1:3", 4), (V{1, 2}));
  EXPECT_EQ(io::select_frames("::2", 5), (V{0, 2, 4}));
  EXPECT_EQ(io::select_frames("1:100:3", 8), (V{1, 4, 7}));
  EXPECT_EQ(io::select_frames(":", 3), (V{0, 1, 2}));
  for (const char* bad : {"a", "1:b", "-1", "1:2:0", "4", "3:1", "1:2:3:4", "1.5", " 1"}) {
    try {
      io::select_frames(bad, 4);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("--frames ") + bad), std::string::npos)
          << e.what();
    }
  }
}

TEST(Export, BadInputExitsTwoWithOneMessage) {
  const auto dir = testing::fresh_directory("export-bad");
  const testing::RemoveOnExit cleanup(dir);
  const fs::path run = make_small_run_file(dir / "run", 4);
  const fs::path empty = make_small_run_file(dir / "empty", 0);
  fs::create_directories(dir / "nothing");
  struct Case {
    std::string args, needle;
  };
  const std::vector<Case> cases = {
      {quoted(run) + " --format pdb", "--format pdb"},
      {quoted(run), "--format"},
      {quoted(run) + " --format xyz --frames 2:x", "--frames 2:x"},
      {quoted(run) + " --format xyz --frames 9", "--frames 9"},
      {quoted(run) + " --format xyz --frames 0:4:0", "STEP"},
      {quoted(dir / "nothing") + " --format xyz", "run.h5"},
      {quoted(dir / "missing") + " --format xyz", "no such directory"},
      {quoted(empty) + " --format xyz", "no frames"},
      {quoted(run) + " --format h5md3d --out " + quoted(dir / "copy.h5"), ".h5md"},
      {quoted(run) + " --format xyz --out " + quoted(dir / "no" / "such" / "t.xyz"),
       "does not exist"},
  };
  for (const Case& c : cases) {
    const auto r = testing::shearcell("export " + c.args, dir);
    EXPECT_EQ(r.status, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(run / "trajectory.xyz"));
  EXPECT_FALSE(fs::exists(dir / "copy.h5"));

  // A run file written by the writer directly, exported with a stride.
  const auto r = testing::shearcell("export " + quoted(run) + " --format xyz --frames 1::2", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::vector<XyzFrame> frames = read_xyz(run / "trajectory.xyz");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].keys.at("Frame"), "1");
  EXPECT_EQ(frames[1].keys.at("Frame"), "3");
  EXPECT_EQ(frames[1].keys.at("Step"), "300");
  EXPECT_EQ(frames[1].keys.at("Lattice"), "5 0 0 1.5 4 0 0 0 1");
  EXPECT_EQ(frames[1].keys.at("VortexSnapshot"), "F");
  EXPECT_EQ(frames[1].rows[0],
            (std::vector<std::string>{"0", "4", "0.5", "0.5", "0.1", "0.1", "-1"}));
}

}  // namespace
}  // namespace shearcell
