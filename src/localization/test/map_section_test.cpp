// The scenario's `map:` section: a CSV / GeoJSON file relative to the scenario, an attachment of
// the recording being replayed, and its errors (bad map file with its line, unknown key with a
// suggestion, two sources, attachment without a recording, missing attachment).

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "vtb/board/registry.hpp"
#include "vtb/board/scenario.hpp"
#include "vtb/core/error.hpp"
#include "vtb/localization/landmark_map.hpp"
#include "vtb/localization/map_section.hpp"
#include "vtb/localization/visual_gps_component.hpp"
#include "vtb/record/playback.hpp"
#include "vtb/record/recorder.hpp"
#include "vtb/record/recording.hpp"

namespace vtb::localization {
namespace {

namespace fs = std::filesystem;
using record::RecordingAttachments;
using record::RecordingWriter;

const char* kCsv =
    "id,class,x,y,z,diameter,height,sigma_xy\n"
    "1,tree,1.5,2.0,0,0.3,0,0.5\n"
    "2,rock,-3,4,0,1.0,0.4,0.2\n";

fs::path scratch() {
  const fs::path dir = fs::path(VTB_BINARY_DIR) / "test-output" / "map-section";
  fs::create_directories(dir / "maps");
  return dir;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream out(p);
  out << text;
}

Registry section_registry() {
  Registry r;
  register_board_types(r);
  record::register_record_types(r);
  register_localization_types(r);
  return r;
}

// Applies the sections of `yaml` (as if it were the file dir/scenario.yaml).
Resources apply_yaml(const std::string& yaml, const std::string& replay_path = {}) {
  Scenario s = parse_scenario(yaml, (scratch() / "scenario.yaml").string());
  Resources resources;
  if (!replay_path.empty())
    resources.put(std::shared_ptr<const Attachments>(std::make_shared<const RecordingAttachments>(replay_path)));
  apply_sections(section_registry(), s, resources);
  return resources;
}

std::string error_of(const std::string& yaml, const std::string& replay_path = {}) {
  try {
    (void)apply_yaml(yaml, replay_path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(MapSection, ReadsACsvFileRelativeToTheScenario) {
  write(scratch() / "maps" / "m.csv", kCsv);
  const Resources r = apply_yaml("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap:\n  file: maps/m.csv\n");
  const LandmarkMap* map = r.find<LandmarkMap>();
  ASSERT_NE(map, nullptr);
  ASSERT_EQ(map->size(), 2u);
  EXPECT_EQ(map->class_name((*map)[1].class_id), "rock");
  EXPECT_DOUBLE_EQ((*map)[0].x, 1.5);
}

TEST(MapSection, ReadsGeoJson) {
  LandmarkMap m = LandmarkMap::from_csv(kCsv, "m.csv");
  write(scratch() / "maps" / "m.geojson", m.to_geojson());
  const Resources r = apply_yaml("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {file: maps/m.geojson}\n");
  ASSERT_NE(r.find<LandmarkMap>(), nullptr);
  EXPECT_EQ(*r.find<LandmarkMap>(), m);
}

TEST(MapSection, BadMapFileNamesItsLine) {
  write(scratch() / "maps" / "bad.csv", "id,class,x,y,z,diameter,height,sigma_xy\n1,tree,1,2,0,0,0,0.5\n2,tree,oops,2,0,0,0,0.5\n");
  const std::string e = error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap:\n  file: maps/bad.csv\n");
  EXPECT_NE(e.find("bad.csv:3"), std::string::npos) << e;
}

TEST(MapSection, MissingFileIsLocatedInTheScenario) {
  const std::string e = error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap:\n  file: maps/none.csv\n");
  EXPECT_NE(e.find("scenario.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("does not exist"), std::string::npos) << e;
}

TEST(MapSection, UnknownKeyHasLineAndSuggestion) {
  const std::string e = error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap:\n  fiel: maps/m.csv\n");
  EXPECT_NE(e.find("scenario.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'fiel'"), std::string::npos) << e;
  EXPECT_NE(e.find("file"), e.find("fiel")) << e;  // the suggestion names 'file'
  EXPECT_NE(e.find("'file'"), std::string::npos) << e;
}

TEST(MapSection, ExactlyOneSource) {
  write(scratch() / "maps" / "m.csv", kCsv);
  EXPECT_NE(error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {file: maps/m.csv, attachment: map.csv}\n").find("both"), std::string::npos);
  EXPECT_NE(error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {}\n").find("names no map"), std::string::npos);
  EXPECT_NE(error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: maps/m.csv\n").find("mapping"), std::string::npos);
}

TEST(MapSection, AttachmentOfTheReplayedRecording) {
  const fs::path rec = scratch() / "with-map.mcap";
  {
    RecordingWriter w(rec);
    w.write_attachment("map.csv", "text/csv", kCsv);
    w.write_attachment("notes.txt", "text/plain", "hello");
    (void)w.close();
  }
  const Resources r = apply_yaml("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {attachment: map.csv}\n", rec.string());
  ASSERT_NE(r.find<LandmarkMap>(), nullptr);
  EXPECT_EQ(r.find<LandmarkMap>()->size(), 2u);

  const std::string missing = error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {attachment: trees.csv}\n", rec.string());
  EXPECT_NE(missing.find("no attachment 'trees.csv'"), std::string::npos) << missing;
  EXPECT_NE(missing.find("map.csv"), std::string::npos) << missing;  // lists what there is
  EXPECT_NE(missing.find("scenario.yaml:4"), std::string::npos) << missing;

  const std::string no_replay = error_of("seed: 1\nduration: 1\ncomponents: [{name: c, type: util.constant}]\nmap: {attachment: map.csv}\n");
  EXPECT_NE(no_replay.find("vtb replay"), std::string::npos) << no_replay;
}

}  // namespace
}  // namespace vtb::localization
