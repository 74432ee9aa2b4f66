// Scene files: every key is read, unknown keys are errors naming the key, and the
// flag syntax (dims, sizes, vectors) is validated.
#include "vl3/pipeline/scene.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "test_support.hpp"
#include "vl3/error.hpp"
#include "vl3/pipeline/frame_loop.hpp"
#include "vl3/pipeline/scene_settings.hpp"
#include "vl3/registry.hpp"
#include "vl3/render/effects.hpp"
#include "vl3/renderer.hpp"

namespace vl3 {
namespace {

using nlohmann::json;

std::string errorOf(const std::string& text) {
  try {
    sceneFromJson(json::parse(text), "scene.json", "/data", builtinRegistries().settings);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Scene, ReadsEveryKey) {
  const Scene scene = sceneFromJson(json::parse(R"({
    "input": "head.raw", "loader": {"dims": [4, 5, 6], "type": "int16", "endian": "big", "spacing": [1, 2, 3]},
    "camera": {"azimuth": 45, "elevation": 10, "projection": "orthographic", "fov": 40},
    "size": "320x200", "step": 0.5, "early_termination": 0.95, "backend": "reference", "frames": 3, "blocks": 2,
    "transfer_function": {"color": [[0, 1, 1, 1]], "opacity": [[0, 0.1]]}, "out": "o.png"})"),
                                    "scene.json", "/data", builtinRegistries().settings);
  EXPECT_EQ(scene.input, "/data/head.raw");
  EXPECT_EQ(*scene.load.dims, Index3(4, 5, 6));
  EXPECT_EQ(*scene.load.type, VoxelType::Int16);
  EXPECT_EQ(*scene.load.endian, Endian::Big);
  EXPECT_EQ(scene.camera.projection, Projection::Orthographic);
  EXPECT_EQ(scene.width, 320);
  EXPECT_EQ(scene.height, 200);
  EXPECT_EQ(scene.frames, 3);
  EXPECT_EQ(scene.out, "/data/o.png");
  EXPECT_TRUE(scene.transferFunction.has_value());
}

TEST(Scene, UnknownKeysAreNamed) {
  EXPECT_NE(errorOf(R"({"inptu": "x"})").find("unknown key 'inptu'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"camera": {"azimuht": 3}})").find("unknown key 'camera.azimuht'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"loader": {"type": "uint7"}})").find("loader.type"), std::string::npos);
  EXPECT_NE(errorOf(R"({"step": "fast"})").find("'step'"), std::string::npos);
}

// Components declare their own settings (flag and scene key) from their folders, and do so when
// they are not compiled in too: a scene naming them parses on every build.
TEST(Scene, ComponentsDeclareTheirOwnSettings) {
  std::map<std::string, std::string> owners;
  for (const auto& setting : builtinRegistries().settings) {
    std::string flag = "--" + setting.key;
    std::replace(flag.begin(), flag.end(), '_', '-');
    EXPECT_EQ(setting.flag, flag) << "a setting's flag is its key, dashed";
    owners[setting.key] = setting.owner;
  }
  EXPECT_EQ(owners["cl_platform"], "opencl");
  EXPECT_EQ(owners["cl_device"], "opencl");
  EXPECT_EQ(owners["gl_context"], "glsl");
  const Scene scene = sceneFromJson(json::parse(R"({"cl_device": "1", "gl_context": "egl"})"), "scene.json", "/data",
                                    builtinRegistries().settings);
  EXPECT_EQ(scene.device.get("cl_device"), "1");
  EXPECT_EQ(scene.device.get("gl_context"), "egl");
  EXPECT_EQ(scene.device.get("cl_platform", "unset"), "unset");
  // Without the components' declarations the same keys are unknown, named with the others.
  try {
    sceneFromJson(json::parse(R"({"cl_device": "1"})"), "scene.json", "/data", {});
    ADD_FAILURE() << "cl_device parsed without its declaration";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'cl_device'"), std::string::npos) << e.what();
  }
}

TEST(Scene, ReadsEffects) {
  const Scene scene = sceneFromJson(json::parse(R"({"effects": {
    "mode": "isosurface", "iso_value": 120,
    "shading": {"ambient": 0.1, "gradient": "trilinear", "gradient_threshold": 2, "lights": [{"headlight": true}, {"direction": [0, 1, 0], "intensity": 0.5}]},
    "clip_planes": [{"point": [1, 2, 3], "normal": [0, 0, 1]}], "jitter": 77}})"),
                                    "scene.json", "/data", builtinRegistries().settings);
  const Effects& e = scene.effects;
  EXPECT_EQ(e.mode, RayMode::Isosurface);
  EXPECT_EQ(e.isoValue, 120.0);
  EXPECT_TRUE(e.shading.enabled);
  EXPECT_EQ(e.shading.ambient, 0.1);
  EXPECT_EQ(e.shading.gradient, GradientMethod::Trilinear);
  EXPECT_EQ(Shading{}.gradient, GradientMethod::Auto);
  ASSERT_EQ(e.shading.lights.size(), 2u);
  EXPECT_EQ(e.shading.lights[0].direction, glm::dvec3(0.0));
  EXPECT_EQ(e.shading.lights[1].intensity, 0.5);
  ASSERT_EQ(e.clipPlanes.size(), 1u);
  EXPECT_EQ(e.clipPlanes[0].point, glm::dvec3(1, 2, 3));
  EXPECT_EQ(*e.jitterSeed, 77u);
  EXPECT_EQ(e.variantName(), "iso+shade+clip+jitter");
  EXPECT_EQ(e.ghostVoxels(1.5), 1 + 1 + 2);  // trilinear, gradient taps, the sample before
  EXPECT_EQ(Effects{}.variantName(), "plain");
  EXPECT_FALSE(Effects{}.any());
  EXPECT_EQ(Effects{}.ghostVoxels(4.0), 1);
}

TEST(Scene, DeviceEffectsCarryTheSceneAndRefuseTooManyPlanes) {
  Effects effects;
  effects.shading.enabled = true;
  effects.isoValue = 7.0;
  for (int i = 0; i < VL3_MAX_PLANES; ++i) effects.clipPlanes.push_back({{1.0 * i, 0, 0}, {1, 0, 0}});
  const Geometry geometry{{10, 20, 30}, {1.0, 2.0, 0.5}, {5.0, 0.0, 0.0}};
  const TransferFunction tf({{0.0, {0.1, 0.2, 0.3}}, {10.0, {0.5, 0.6, 0.7}}}, {{0.0, 0.5}}, 1.0);
  const device::Vl3Effects fx = deviceEffects(effects, geometry, tf, nullptr, "opencl");
  EXPECT_EQ(fx.planeCount, VL3_MAX_PLANES);
  EXPECT_EQ(fx.lightCount, 1);  // no lights given: one headlight
  EXPECT_EQ(fx.lights[0][3], 1.0f);
  // Plane 3 (x > 3 in world units) in index space: dot((1, 0, 0) * spacing, p) > 3 - 5.
  EXPECT_EQ(fx.planes[3][0], 1.0f);
  EXPECT_EQ(fx.planes[3][3], -2.0f);
  EXPECT_FLOAT_EQ(fx.isoColour[0], 0.1f + 0.7f * 0.4f);
  EXPECT_EQ(fx.last[2], 29.0f);
  effects.clipPlanes.push_back({{0, 0, 0}, {0, 1, 0}});
  try {
    deviceEffects(effects, geometry, tf, nullptr, "opencl");
    ADD_FAILURE() << "nine planes must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("at most 8 clip planes"), std::string::npos) << e.what();
  }
}

TEST(Scene, BadEffectsAreNamed) {
  EXPECT_NE(errorOf(R"({"effects": {"shade": true}})").find("unknown key 'effects.shade'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"mode": "xray"}})").find("'effects.mode' is 'xray'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"mode": "isosurface"}})").find("iso_value"), std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"clip_planes": [{"normal": [0, 0, 0]}]}})").find("must not be zero"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"jitter": -3}})").find("'effects.jitter'"), std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"shading": {"specular": -1}}})").find("must not be negative"), std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"shading": {"gradient": "sobel"}}})").find("'effects.shading.gradient' is 'sobel'"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"mode": "mip", "pre_integrated": true}})").find("emission-absorption only"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"shading": {"lights": [{"intensity": 1}]}}})").find("headlight"),
            std::string::npos);
}

// Enum names come from one table each: every name parses back to the value that prints
// it, and a bad name lists the choices.
TEST(Scene, EnumNamesRoundTrip) {
  for (Interpolation i : {Interpolation::Exact, Interpolation::Filtered, Interpolation::Nearest})
    EXPECT_EQ(parseInterpolation(interpolationName(i), "--interpolation"), i);
  for (Projection p : {Projection::Perspective, Projection::Orthographic})
    EXPECT_EQ(parseProjection(nameOf(kProjectionNames, p), "--projection"), p);
  EXPECT_STREQ(rayModeName(RayMode::MaximumIntensity), "mip");
  auto message = [](auto parse) {
    try {
      parse();
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message([] {
              parseInterpolation("cubic", "--interpolation");
            }).find("expected 'exact', 'filtered' or 'nearest', got 'cubic'"),
            std::string::npos);
  EXPECT_NE(message([] {
              parseProjection("fisheye", "--projection");
            }).find("expected perspective or orthographic, got 'fisheye'"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"camera": {"projection": "fisheye"}})")
                .find("'camera.projection' is 'fisheye'; expected perspective or orthographic"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"effects": {"mode": "xray"}})").find("expected emission-absorption, mip or isosurface"),
            std::string::npos);
}

// A value for every scene setting that differs from its default, as a scene file writes it and,
// for a setting with a flag, as the flag spells it. A setting added to the table without a row
// here fails the tests below, naming its key.
struct SettingSample {
  json file;
  std::string flag;  // "" for a file-only setting
};

std::map<std::string, SettingSample> settingSamples() {
  const std::string tf = test::testData("low_opacity_tf.json");
  return {
      {"input", {"/data/v.raw", "/data/v.raw"}},
      {"loader.dims", {{4, 5, 6}, "4,5,6"}},
      {"loader.type", {"int16", "int16"}},
      {"loader.endian", {"big", "big"}},
      {"loader.spacing", {{1.0, 2.0, 3.0}, "1,2,3"}},
      {"loader.origin", {{-1.0, 0.5, 2.0}, "-1,0.5,2"}},
      {"loader.header_bytes", {16, "16"}},
      {"loader.name", {"raw", "raw"}},
      {"loader.array", {"density", "density"}},
      {"loader.component", {"x", "x"}},
      {"backend", {"reference", "reference"}},
      {"interpolation", {"filtered", "filtered"}},
      {"size", {"320x200", "320x200"}},
      {"step", {0.5, "0.5"}},
      {"transfer_function", {tf, tf}},
      {"camera.azimuth", {45.0, "45"}},
      {"camera.elevation", {-10.0, "-10"}},
      {"camera.fov", {40.0, "40"}},
      {"camera.projection", {"orthographic", "orthographic"}},
      {"camera.slice", {true, ""}},
      {"camera.near", {0.25, ""}},
      {"camera.eye", {{1.0, 2.0, 3.0}, ""}},
      {"camera.target", {{0.0, 1.0, 0.0}, ""}},
      {"camera.up", {{0.0, 0.0, 1.0}, ""}},
      {"camera.ortho_height", {7.5, ""}},
      {"frames", {3, "3"}},
      {"blocks", {2, "2"}},
      {"threads", {4, "4"}},
      {"early_termination", {0.95, "0.95"}},
      {"background", {{0.25, 0.5, 1.0}, "0.25,0.5,1"}},
      {"out", {"/out/o.png", "/out/o.png"}},
      {"timings", {"/out/t.jsonl", "/out/t.jsonl"}},
      {"compositor", {"radix-k", "radix-k"}},
      {"radix_k", {"4,2", "4,2"}},
      {"compress", {true, ""}},
      {"wire", {"half", "half"}},
      {"shared_memory", {"off", "off"}},
      {"densify", {true, ""}},
      {"blend_engine", {"gl", "gl"}},
      {"encode_on", {"root", "root"}},
      {"calibration", {"/cal/tbb.json", "/cal/tbb.json"}},
      {"effects",
       {json::parse(R"({"mode": "isosurface", "iso_value": 0.5, "jitter": 7, "clip_planes":
                      [{"point": [0, 0, 0], "normal": [1, 0, 0]}], "shading": {"ambient": 0.1, "gradient": "precomputed", "lights":
                      [{"headlight": true}, {"direction": [0, 1, 0], "intensity": 0.5}]}})"),
        ""}},
  };
}

json fileWith(const SceneSetting& setting, const json& value) {
  json file = json::object();
  (setting.group().empty() ? file : file[setting.group()])[setting.name()] = value;
  return file;
}

json written(const Scene& scene, const SceneSetting& setting) {
  const json all = sceneToJson(scene);
  const json* holder = setting.group().empty() ? &all : all.contains(setting.group()) ? &all[setting.group()] : nullptr;
  return holder && holder->contains(setting.name()) ? (*holder)[setting.name()] : json();
}

// Every setting of the table reads its file key, writes what it read in the same syntax, and
// takes its flag's text to the same value: the file and the flag of a setting cannot drift.
TEST(SceneSettings, EachReadsItsKeyAndItsFlagAlike) {
  const auto samples = settingSamples();
  std::set<std::string> flags;
  for (const auto& setting : sceneSettings()) {
    SCOPED_TRACE(setting.key);
    const auto sample = samples.find(setting.key);
    ASSERT_NE(sample, samples.end()) << "no sample value for the setting '" << setting.key << "'";
    const Scene fromFile = sceneFromJson(fileWith(setting, sample->second.file), "scene.json", "/", {});
    const json value = written(fromFile, setting);
    EXPECT_NE(value, written(Scene{}, setting)) << "the sample did not change the setting";
    json expected = sceneToJson(Scene{});
    expected.merge_patch(fileWith(setting, value));
    EXPECT_EQ(sceneToJson(fromFile), expected) << "the key changed another setting";
    EXPECT_EQ(value, written(sceneFromJson(fileWith(setting, value), "scene.json", "/", {}), setting))
        << "what it writes does not read back";
    EXPECT_EQ(setting.flag.empty(), sample->second.flag.empty() && !setting.isSwitch);
    if (setting.flag.empty()) continue;
    EXPECT_TRUE(flags.insert(setting.flagName()).second) << setting.flagName() << " twice";
    Scene fromFlag;
    setting.parse(fromFlag, sample->second.flag, setting.flagName());
    EXPECT_EQ(written(fromFlag, setting), value) << setting.flagName() << " " << sample->second.flag;
  }
  EXPECT_EQ(samples.size(), sceneSettings().size()) << "a sample names a setting the table lacks";
}

// A whole scene written out reads back to the same scene (ranks compare scenes this way).
TEST(SceneSettings, AWrittenSceneReadsBack) {
  json file = json::object();
  for (const auto& setting : sceneSettings()) {
    const json one = fileWith(setting, settingSamples().at(setting.key).file);
    file.merge_patch(one);
  }
  const json once = sceneToJson(sceneFromJson(file, "scene.json", "/", {}));
  EXPECT_EQ(sceneToJson(sceneFromJson(once, "scene.json", "/", {})), once);
}

// A bad value names the flag given, or the key and the file.
TEST(SceneSettings, BadValuesNameTheFlagOrTheKey) {
  const auto& table = sceneSettings();
  const auto step = std::find_if(table.begin(), table.end(), [](const auto& s) { return s.key == "step"; });
  const auto fov = std::find_if(table.begin(), table.end(), [](const auto& s) { return s.key == "camera.fov"; });
  ASSERT_NE(step, table.end());
  ASSERT_NE(fov, table.end());
  Scene scene;
  test::expectErrorMentioning([&] { step->parse(scene, "nan", "--step"); }, {"--step", "'nan'"});
  test::expectErrorMentioning([&] { step->parse(scene, "1.5x", "--step"); }, {"--step", "'1.5x'"});
  test::expectErrorMentioning([&] { fov->parse(scene, "180", "--fov"); }, {"--fov", "between 0 and 180"});
  EXPECT_NE(errorOf(R"({"camera": {"fov": 0}})").find("scene.json: 'camera.fov' must be between 0 and 180"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"frames": 1.5})").find("'frames' must be an integer"), std::string::npos);
  EXPECT_NE(errorOf(R"({"threads": 4294967296})").find("'threads' is out of range"), std::string::npos);
  EXPECT_NE(errorOf(R"({"loader": {"header_bytes": -1}})").find("'loader.header_bytes' is out of range"),
            std::string::npos);
  EXPECT_NE(errorOf(R"({"loader": {"dims": [4, 5.5, 6]}})").find("'loader.dims' must be an array of 3 integers"),
            std::string::npos);
}

TEST(Scene, FlagSyntax) {
  int w = 0, h = 0;
  parseImageSize("1024x768", w, h, "--size");
  EXPECT_EQ(w, 1024);
  EXPECT_EQ(h, 768);
  EXPECT_THROW(parseImageSize("0x10", w, h, "--size"), Error);
  EXPECT_THROW(parseImageSize("40000x10", w, h, "--size"), Error);
  EXPECT_THROW(parseImageSize("10by10", w, h, "--size"), Error);
  EXPECT_EQ(parseDims("3,4,5", "--dims"), Index3(3, 4, 5));
  EXPECT_THROW(parseDims("3,0,5", "--dims"), Error);
  EXPECT_THROW(parseDims("3,-4,5", "--dims"), Error);
  EXPECT_THROW(parseDims("4294967296,4294967296,4", "--dims"), Error);  // overflows 64 bits
  EXPECT_THROW(parseVec3("1,2", "--spacing"), Error);
  EXPECT_THROW(parseVec3("1,x,2", "--spacing"), Error);
}

TEST(Scene, OrbitFramesTurnAboutTheVolume) {
  Geometry g;
  g.dims = {11, 11, 11};
  CameraSpec spec;
  spec.elevation = 0.0;
  const Camera a = frameCamera(spec, g, 1.0, 0, 4), b = frameCamera(spec, g, 1.0, 2, 4);
  const glm::dvec3 centre(5.0);
  EXPECT_NEAR(glm::length(a.eye - centre), glm::length(b.eye - centre), 1e-9);
  EXPECT_NEAR(glm::dot(glm::normalize(a.eye - centre), glm::normalize(b.eye - centre)), -1.0, 1e-9);
}

// A frame record carries the view it was rendered with, so the model can plan that frame's
// footprints again (calibration); a malformed one is refused naming the field.
TEST(FrameRecord, CarriesItsCameraAndVolumeLattice) {
  Scene scene;
  scene.width = 64;
  scene.height = 48;
  Geometry geometry;
  geometry.dims = Index3(10, 20, 30);
  geometry.spacing = {0.5, 1.0, 2.0};
  geometry.origin = {-1.0, 2.0, 3.5};
  Camera camera = orbitCamera(geometry, 35, 10, 4.0 / 3.0, Projection::Orthographic);
  camera.nearDistance = 0.25;
  const auto record = frameRecord(scene, geometry, camera, VoxelType::UInt8, "tbb", 3, 2, StageTimer{});
  const auto back = recordCamera(record);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->projection, camera.projection);
  EXPECT_EQ(back->eye, camera.eye);
  EXPECT_EQ(back->target, camera.target);
  EXPECT_EQ(back->up, camera.up);
  EXPECT_EQ(back->orthoHeight, camera.orthoHeight);
  EXPECT_EQ(back->nearDistance, 0.25);
  const auto lattice = recordGeometry(record);
  ASSERT_TRUE(lattice.has_value());
  EXPECT_EQ(lattice->dims, geometry.dims);
  EXPECT_EQ(lattice->spacing, geometry.spacing);
  EXPECT_EQ(lattice->origin, geometry.origin);
  EXPECT_FALSE(recordCamera(nlohmann::json{{"frame", 0}}).has_value());  // a record from before
  auto broken = record;
  broken["camera"].erase("up");
  test::expectErrorMentioning([&] { recordCamera(broken); }, {"camera.up"});
  broken = record;
  broken["camera"]["projection"] = "fisheye";
  test::expectErrorMentioning([&] { recordCamera(broken); }, {"camera.projection"});
  broken = record;
  broken["geometry"]["spacing"] = {1, 2};
  test::expectErrorMentioning([&] { recordGeometry(broken); }, {"geometry.spacing"});
}

}  // namespace
}  // namespace vl3
