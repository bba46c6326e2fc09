// Tests of the map file: JSON save and load (exact round trip, every error names the file,
// the line and the field) and the SVG picture.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "navmap/error.hpp"
#include "navmap/map/map_io.hpp"
#include "navmap/map/nav_map.hpp"
#include "support/map_fixtures.hpp"

namespace navmap {
namespace {

using test::Mapper;
using test::Room;
using test::RoomMap;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/navmap_map_io_test_" + name;
}

TEST(MapIo, JsonRoundTripGivesTheSameMap) {
  const RoomMap& room = Room();
  const NavMap& map = room.mapper.map;
  const std::string path = TempPath("round_trip.json");
  SaveMap(map, path);
  NavMap loaded = LoadMap(path);
  EXPECT_EQ(MapToJson(loaded), MapToJson(map));
  ASSERT_EQ(loaded.segments().size(), map.segments().size());
  for (std::size_t i = 0; i < map.segments().size(); ++i) {
    const MapSegment &a = map.segments()[i], &b = loaded.segments()[i];
    EXPECT_EQ(a.segment.start, b.segment.start);
    EXPECT_EQ(a.segment.end, b.segment.end);
    EXPECT_EQ(a.segment.line.c(), b.segment.line.c());
    EXPECT_EQ(a.segment.covariance, b.segment.covariance);
    EXPECT_EQ(a.start_kind, b.start_kind);
    EXPECT_EQ(a.end_link, b.end_link);
    EXPECT_EQ(a.observations, b.observations);
  }
  EXPECT_EQ(loaded.num_points(), map.num_points());
  EXPECT_EQ(loaded.num_visibility_polygons(), map.num_visibility_polygons());
  EXPECT_EQ(loaded.Polygons(), map.Polygons());
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-1.0, 21.0), uy(-1.0, 9.0);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    EXPECT_EQ(loaded.Classify(p), map.Classify(p));
    EXPECT_EQ(loaded.NearestPoint(p, 0.5), map.NearestPoint(p, 0.5));
  }
  // The refit state came back too: the same next scan changes both maps identically.
  NavMap original = map;
  const Pose2 pose(6.0, 2.0, 1.0);
  const sim::SimulatedScan s = room.mapper.simulator.Simulate(room.world, pose, 77);
  IepfSegmenter segmenter;
  const std::vector<Segment> segs = segmenter.Run(s.scan).segments;
  original.Insert(segs, s.scan, pose);
  loaded.Insert(segs, s.scan, pose);
  EXPECT_EQ(MapToJson(loaded), MapToJson(original));
  std::remove(path.c_str());
}

std::string Edited(const std::string& json, const std::string& from, const std::string& to) {
  const std::size_t at = json.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? json : json.substr(0, at) + to + json.substr(at + from.size());
}

void ExpectParseError(const std::string& json, const std::vector<std::string>& parts) {
  try {
    (void)MapFromJson(json, "map.json");
    ADD_FAILURE() << "no ParseError for " << parts.front();
  } catch (const ParseError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.file(), "map.json");
    EXPECT_EQ(what.rfind("map.json:", 0), 0u) << what;
    for (const auto& part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST(MapIo, EveryParameterRoundTrips) {
  MapParams p;
  p.merge_angle_rad = 0.041;
  p.merge_angle_sigmas = 2.5;
  p.merge_max_angle_rad = 0.3;
  p.merge_offset_m = 0.07;
  p.merge_gap_m = 0.25;
  p.end_window_m = 0.18;
  p.corner_distance_m = 0.14;
  p.corner_min_angle_rad = 0.2;
  p.cell_size_m = 0.9;
  p.point_cell_m = 0.04;
  p.occupied_distance_m = 0.11;
  p.occlusion_jump_m = 0.35;
  p.no_return_free_m = 0.7;
  p.new_max_angle_sigma_rad = 0.08;
  p.see_through_margin_m = 0.16;
  p.contradiction_distance_m = 0.13;
  p.visibility_tolerance_m = 0.03;
  p.visibility_min_distance_m = 0.2;
  p.visibility_min_angle_rad = 0.15;
  p.visibility_min_new_fraction = 0.03;
  const MapParams q = MapFromJson(MapToJson(NavMap(p)), "params.json").params();
  const std::string json = MapToJson(NavMap(q));
  EXPECT_EQ(json, MapToJson(NavMap(p)));
  EXPECT_EQ(q.merge_angle_rad, p.merge_angle_rad);
  EXPECT_EQ(q.merge_angle_sigmas, p.merge_angle_sigmas);
  EXPECT_EQ(q.merge_max_angle_rad, p.merge_max_angle_rad);
  EXPECT_EQ(q.merge_offset_m, p.merge_offset_m);
  EXPECT_EQ(q.merge_gap_m, p.merge_gap_m);
  EXPECT_EQ(q.end_window_m, p.end_window_m);
  EXPECT_EQ(q.corner_distance_m, p.corner_distance_m);
  EXPECT_EQ(q.corner_min_angle_rad, p.corner_min_angle_rad);
  EXPECT_EQ(q.cell_size_m, p.cell_size_m);
  EXPECT_EQ(q.point_cell_m, p.point_cell_m);
  EXPECT_EQ(q.occupied_distance_m, p.occupied_distance_m);
  EXPECT_EQ(q.occlusion_jump_m, p.occlusion_jump_m);
  EXPECT_EQ(q.no_return_free_m, p.no_return_free_m);
  EXPECT_EQ(q.new_max_angle_sigma_rad, p.new_max_angle_sigma_rad);
  EXPECT_EQ(q.see_through_margin_m, p.see_through_margin_m);
  EXPECT_EQ(q.contradiction_distance_m, p.contradiction_distance_m);
  EXPECT_EQ(q.visibility_tolerance_m, p.visibility_tolerance_m);
  EXPECT_EQ(q.visibility_min_distance_m, p.visibility_min_distance_m);
  EXPECT_EQ(q.visibility_min_angle_rad, p.visibility_min_angle_rad);
  EXPECT_EQ(q.visibility_min_new_fraction, p.visibility_min_new_fraction);
  // A missing parameter is named.
  ExpectParseError(Edited(json, "\"cell_size_m\": 0.9, ", ""),
                   {"params: missing field \"cell_size_m\""});
}

TEST(MapIo, CorruptJsonThrowsParseErrorNamingTheField) {
  Mapper m;
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.0, 4.5, 0.0), 3);
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.5, 4.0, 0.5), 4);
  const std::string json = MapToJson(m.map);
  ASSERT_NO_THROW((void)MapFromJson(json, "map.json"));
  ExpectParseError(Edited(json, "\"version\": 1", "\"version\": 2"),
                   {"version: unsupported version 2 (expected 1)"});
  ExpectParseError(Edited(json, "\"format\": \"navmap-map\"", "\"format\": \"other\""),
                   {"format: expected \"navmap-map\""});
  ExpectParseError(Edited(json, "\"format\": \"navmap-map\"", "\"format\": 3"),
                   {"format: expected a string"});
  const std::size_t obs_at = json.find("\"observations\": ");
  const std::string no_observations =
      json.substr(0, obs_at) + json.substr(json.find(", ", obs_at) + 2);
  ExpectParseError(no_observations, {"segments[0]: missing field \"observations\""});
  ExpectParseError(Edited(json, "\"observations\": ", "\"observation\": "),
                   {"segments[0].observation: unknown field"});
  const std::size_t line_at = json.find("\"line\": [");
  const std::size_t comma = json.find(',', line_at);
  ExpectParseError(json.substr(0, comma) + "]" + json.substr(json.find(']', comma) + 1),
                   {"segments[0].line: expected an array of 3 elements"});
  ExpectParseError(Edited(json, "\"line\": [", "\"line\": [0.5, "),
                   {"segments[0].line: expected an array of 3 elements"});
  ExpectParseError(Edited(json, "\"num_points\": ", "\"num_points\": -"),
                   {"segments[0].num_points"});
  ExpectParseError(Edited(json, "\"start_kind\": \"", "\"start_kind\": \"x"),
                   {"segments[0].start_kind: invalid endpoint kind"});
  ExpectParseError(Edited(json, "\"version\": 1,", "\"version\": 1, \"extra\": true,"),
                   {"extra: unknown field"});
  ExpectParseError(Edited(json, "\"merge_gap_m\": 0.3", "\"merge_gap_m\": -0.3"),
                   {"params.merge_gap_m: must be >= 0 (is -0.3)"});
  ExpectParseError(Edited(json, "\"sxx\": ", "\"sxx\": -"), {"segments[0].fit.sxx: must be >= 0"});
  ExpectParseError(Edited(json, "\"points\": [\n    [", "\"points\": [\n    [1e9, "),
                   {"points[0]"});
  ExpectParseError(Edited(json, "\"visibility\": [",
                          "\"visibility\": [{\"pose\": [0, 0, 0], \"vertices\": [[0, 0]]}, "),
                   {"visibility[0].vertices: a polygon needs at least 3 vertices"});
  ExpectParseError(json.substr(0, json.size() / 2), {"map.json:"});
  ExpectParseError("{\"format\": \"navmap-map\", \"format\": 1}", {"duplicate key \"format\""});
}

TEST(MapIo, InconsistentOrMissingFilesThrowParseErrorWithTheFileName) {
  Mapper m;
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.0, 4.5, 0.0), 3);
  m.Insert(sim::RoomWithBoxesWorld(), Pose2(4.5, 4.0, 0.5), 4);
  const std::string json = MapToJson(m.map);
  // A link that does not point back: segment n's end_link moved to another segment.
  const int count = static_cast<int>(m.map.segments().size());
  std::size_t at = 0;
  int n = -1, k = -1;
  while (k < 0 && (at = json.find("\"end_link\": ", at)) != std::string::npos) {
    at += std::string("\"end_link\": ").size();
    k = std::stoi(json.substr(at, 12));
    ++n;
  }
  ASSERT_GE(k, 0) << "no corner in the map";
  ASSERT_GE(count, 3);
  int other = (k + 1) % count;
  if (other == n) other = (k + 2) % count;
  const std::string relinked =
      json.substr(0, at) + std::to_string(other) + json.substr(json.find(',', at));
  ExpectParseError(relinked, {"segments[" + std::to_string(n) +
                              "].end_link: the linked segment's start_link does not point back"});
  // A file that does not exist, and the file name in errors.
  EXPECT_THROW((void)LoadMap(TempPath("missing.json")), ParseError);
  const std::string path = TempPath("corrupt.json");
  std::ofstream(path) << Edited(json, "\"version\": 1", "\"version\": 7");
  try {
    (void)LoadMap(path);
    ADD_FAILURE() << "no ParseError";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find(path + ":3: version: unsupported version 7"),
              std::string::npos)
        << e.what();
  }
  std::remove(path.c_str());
}

TEST(MapIo, SvgDrawsTheSegmentsTrajectoriesAndCaption) {
  const RoomMap& room = Room();
  std::vector<Pose2> odometry;
  for (const Pose2& p : room.poses) odometry.emplace_back(p.x() + 0.1, p.y(), p.theta());
  const std::string path = TempPath("map.svg");
  MapSvgOptions options;
  options.caption = "RoomWithBoxesWorld, 300 scans";
  SaveMapSvg(room.mapper.map, path, room.poses, odometry, options);
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string svg = text.str();
  std::size_t lines = 0;
  for (std::size_t at = svg.find("stroke:#212121"); at != std::string::npos;
       at = svg.find("stroke:#212121", at + 1))
    ++lines;
  EXPECT_EQ(lines, room.mapper.map.segments().size());
  EXPECT_NE(svg.find("stroke:#1565c0"), std::string::npos);    // trajectory
  EXPECT_NE(svg.find("stroke-dasharray"), std::string::npos);  // odometry
  EXPECT_NE(svg.find("fill:#dcebf7"), std::string::npos);      // seen-free area
  EXPECT_NE(svg.find("RoomWithBoxesWorld, 300 scans"), std::string::npos);
  EXPECT_NE(svg.find(std::to_string(room.mapper.map.segments().size()) + " segments"),
            std::string::npos);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_THROW(SaveMapSvg(room.mapper.map, "/nonexistent-dir/map.svg"), Error);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace navmap
