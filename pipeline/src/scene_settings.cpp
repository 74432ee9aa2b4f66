// The table of scene settings: one row per setting, built from codecs that turn one value type to
// and from a file's JSON and a flag's text, so the file and the flag of a setting cannot drift.
#include "vl3/pipeline/scene_settings.hpp"

#include <limits>
#include <nlohmann/json.hpp>

#include "json_fields.hpp"
#include "vl3/error.hpp"
#include "vl3/io.hpp"
#include "vl3/parse.hpp"

namespace vl3 {
namespace {

using nlohmann::json;
using namespace json_fields;

// A codec: `fromFile(value, file, key)`, `fromFlag(text, flag)` and `toFile(value)` for one type.
struct Valued {
  static constexpr bool isSwitch = false;
  static constexpr const char* metavar = "TEXT";  // the flag's value, as its help shows it
};

struct Number : Valued {
  static constexpr const char* metavar = "NUMBER";
  static double fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return number(v, file.source, key);
  }
  static double fromFlag(const std::string& text, const std::string& flag) { return parseNumber(text, flag); }
  static json toFile(double value) { return value; }
};

// The camera's vertical field of view: strictly between 0 and 180 degrees.
struct Degrees : Valued {
  static constexpr const char* metavar = "DEGREES";
  static double checked(double degrees, const std::string& where, const std::string& key) {
    if (!(degrees > 0.0 && degrees < 180.0)) fail(where, key + "must be between 0 and 180 degrees");
    return degrees;
  }
  static double fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return checked(number(v, file.source, key), file.source, "'" + key + "' ");
  }
  static double fromFlag(const std::string& text, const std::string& flag) {
    return checked(parseNumber(text, flag), flag, "");
  }
  static json toFile(double value) { return value; }
};

template <class T, std::int64_t Min = std::numeric_limits<T>::min()>
struct Integer : Valued {
  static constexpr const char* metavar = "INT";
  static T fromFile(const json& v, const SceneFile& file, const std::string& key) {
    if (!v.is_number_integer()) fail(file.source, "'" + key + "' must be an integer");
    return inRange(v.get<std::int64_t>(), file.source, "'" + key + "' ");
  }
  static T fromFlag(const std::string& text, const std::string& flag) {
    return inRange(parseInteger(text, flag), flag, "");
  }
  static T inRange(std::int64_t value, const std::string& where, const std::string& key) {
    if (value < Min || value > std::numeric_limits<T>::max())
      fail(where, key + "is out of range: " + std::to_string(value));
    return static_cast<T>(value);
  }
  static json toFile(T value) { return value; }
};

struct Text : Valued {
  static std::string fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return text(v, file.source, key);
  }
  static std::string fromFlag(const std::string& text, const std::string&) { return text; }
  static json toFile(const std::string& value) { return value.empty() ? json() : json(value); }
};

// A file path: relative to the scene file's folder there, as given on a flag.
struct Path : Text {
  static constexpr const char* metavar = "PATH";
  static std::string fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return joinPath(file.baseDir, text(v, file.source, key));
  }
};

// A volume to read: a path, or a synthetic:NAME:SIZE volume, which is no path.
struct Input : Text {
  static constexpr const char* metavar = "PATH";
  static std::string resolve(const std::string& path, const SceneFile& file) {
    return path.rfind("synthetic:", 0) == 0 ? path : joinPath(file.baseDir, path);
  }
  static std::string fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return resolve(text(v, file.source, key), file);
  }
};

struct Switch {
  static constexpr bool isSwitch = true;
  static constexpr const char* metavar = "";
  static bool fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return boolean(v, file.source, key);
  }
  static bool fromFlag(const std::string&, const std::string&) { return true; }
  static json toFile(bool value) { return value; }
};

// A switch that may be left unset (the setting then follows its own default rule).
struct OptionalSwitch {
  static constexpr bool isSwitch = true;
  static constexpr const char* metavar = "";
  static std::optional<bool> fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return boolean(v, file.source, key);
  }
  static std::optional<bool> fromFlag(const std::string&, const std::string&) { return true; }
  static json toFile(const std::optional<bool>& value) { return value ? json(*value) : json(); }
};

struct Vec3 : Valued {
  static constexpr const char* metavar = "X,Y,Z";
  static glm::dvec3 fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return vec3(v, file.source, key);
  }
  static glm::dvec3 fromFlag(const std::string& text, const std::string& flag) { return parseVec3(text, flag); }
  static json toFile(const glm::dvec3& v) { return json::array({v.x, v.y, v.z}); }
};

struct Dims : Valued {
  static constexpr const char* metavar = "X,Y,Z";
  static Index3 fromFile(const json& v, const SceneFile& file, const std::string& key) {
    if (!v.is_array() || v.size() != 3 || !v[0].is_number_integer() || !v[1].is_number_integer() ||
        !v[2].is_number_integer())
      fail(file.source, "'" + key + "' must be an array of 3 integers");
    const Index3 dims(v[0].get<std::int64_t>(), v[1].get<std::int64_t>(), v[2].get<std::int64_t>());
    checkedVoxelCount(dims, file.source + ": " + key);
    return dims;
  }
  static Index3 fromFlag(const std::string& text, const std::string& flag) { return parseDims(text, flag); }
  static json toFile(const Index3& d) { return json::array({d.x, d.y, d.z}); }
};

struct IntList : Valued {
  static constexpr const char* metavar = "K1,K2,..";
  static std::vector<int> fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return parseIntList(text(v, file.source, key), file.source + ": " + key);
  }
  static std::vector<int> fromFlag(const std::string& text, const std::string& flag) {
    return parseIntList(text, flag);
  }
  static json toFile(const std::vector<int>& values) {
    if (values.empty()) return json();
    std::string list = std::to_string(values.front());
    for (std::size_t i = 1; i < values.size(); ++i) {
      list += ',';  // appended apart: GCC 12 warns wrongly of overlap in "," + std::to_string()
      list += std::to_string(values[i]);
    }
    return list;
  }
};

struct InterpolationName : Valued {
  static constexpr const char* metavar = "NAME";
  static Interpolation fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return parseInterpolation(text(v, file.source, key), file.source + ": " + key);
  }
  static Interpolation fromFlag(const std::string& text, const std::string& flag) {
    return parseInterpolation(text, flag);
  }
  static json toFile(Interpolation value) { return interpolationName(value); }
};

struct ProjectionName : Valued {
  static constexpr const char* metavar = "NAME";
  static Projection fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return named(v, kProjectionNames, file.source, key);
  }
  static Projection fromFlag(const std::string& text, const std::string& flag) { return parseProjection(text, flag); }
  static json toFile(Projection value) { return nameOf(kProjectionNames, value); }
};

struct VoxelTypeName : Valued {
  static constexpr const char* metavar = "TYPE";
  static VoxelType fromFile(const json& v, const SceneFile& file, const std::string& key) {
    const auto name = text(v, file.source, key);
    const auto type = parseVoxelType(name);
    if (!type) fail(file.source, "'" + key + "' is '" + name + "'; expected one of " + voxelTypeNames());
    return *type;
  }
  static VoxelType fromFlag(const std::string& text, const std::string& flag) {
    const auto type = parseVoxelType(text);
    if (!type) fail(flag, "unknown voxel type '" + text + "' (expected " + voxelTypeNames() + ")");
    return *type;
  }
  static json toFile(VoxelType type) { return std::string(voxelTypeName(type)); }
};

struct EndianName : Valued {
  static constexpr const char* metavar = "ORDER";
  static Endian fromFile(const json& v, const SceneFile& file, const std::string& key) {
    const auto name = text(v, file.source, key);
    const auto endian = parseEndian(name);
    if (!endian) fail(file.source, "'" + key + "' is '" + name + "'; expected little or big");
    return *endian;
  }
  static Endian fromFlag(const std::string& text, const std::string& flag) {
    const auto endian = parseEndian(text);
    if (!endian) fail(flag, "expected little or big, got '" + text + "'");
    return *endian;
  }
  static json toFile(Endian endian) { return endian == Endian::Big ? "big" : "little"; }
};

// A setting that may be unset (the loader's header decides, say): null when unset.
template <class Codec>
struct Optional : Valued {
  static constexpr const char* metavar = Codec::metavar;
  using Value = decltype(Codec::fromFlag(std::string(), std::string()));
  static std::optional<Value> fromFile(const json& v, const SceneFile& file, const std::string& key) {
    return Codec::fromFile(v, file, key);
  }
  static std::optional<Value> fromFlag(const std::string& text, const std::string& flag) {
    return Codec::fromFlag(text, flag);
  }
  static json toFile(const std::optional<Value>& value) { return value ? Codec::toFile(*value) : json(); }
};

// One row: `access` is a generic lambda giving the setting's member of a Scene (const or not).
template <class Codec, class Access>
SceneSetting field(const std::string& key, const std::string& flag, const std::string& help, Access access) {
  SceneSetting setting{key, flag, help, Codec::metavar, Codec::isSwitch, {}, {}, {}};
  setting.read = [access, key](Scene& scene, const json& value, const SceneFile& file) {
    access(scene) = Codec::fromFile(value, file, key);
  };
  setting.parse = [access](Scene& scene, const std::string& text, const std::string& flagName) {
    access(scene) = Codec::fromFlag(text, flagName);
  };
  setting.write = [access](const Scene& scene) { return Codec::toFile(access(scene)); };
  return setting;
}

SceneSetting imageSize() {
  SceneSetting setting{"size", "--size", "image size (default 512x512)", "WxH", false, {}, {}, {}};
  setting.read = [](Scene& scene, const json& value, const SceneFile& file) {
    parseImageSize(text(value, file.source, "size"), scene.width, scene.height, file.source + ": size");
  };
  setting.parse = [](Scene& scene, const std::string& text, const std::string& flag) {
    parseImageSize(text, scene.width, scene.height, flag);
  };
  setting.write = [](const Scene& scene) { return std::to_string(scene.width) + "x" + std::to_string(scene.height); };
  return setting;
}

// A file's transfer function is inline JSON or a file's path; the flag's is a path.
SceneSetting transferFunction() {
  SceneSetting setting{"transfer_function", "--tf", "transfer function JSON file", "PATH", false, {}, {}, {}};
  setting.read = [](Scene& scene, const json& value, const SceneFile& file) {
    scene.transferFunction = value.is_string()
                                 ? TransferFunction::fromFile(Input::resolve(value.get<std::string>(), file))
                                 : TransferFunction::fromJson(value, file.source + ": transfer_function");
  };
  setting.parse = [](Scene& scene, const std::string& text, const std::string&) {
    scene.transferFunction = TransferFunction::fromFile(text);
  };
  setting.write = [](const Scene& scene) { return scene.transferFunction ? scene.transferFunction->toJson() : json(); };
  return setting;
}

// The ray's effects have no flags: they are a scene file's "effects" object.
SceneSetting effects() {
  SceneSetting setting{"effects", "", "", "", false, {}, {}, {}};
  setting.read = [](Scene& scene, const json& value, const SceneFile& file) {
    scene.effects = effectsFromJson(value, file.source);
  };
  setting.write = [](const Scene& scene) { return effectsToJson(scene.effects); };
  return setting;
}

std::vector<SceneSetting> loaderSettings() {
  return {
      field<Optional<Dims>>(
          "loader.dims", "--dims", "raw data dimensions X,Y,Z", [](auto& s) -> auto& { return s.load.dims; }),
      field<Optional<VoxelTypeName>>(
          "loader.type", "--type", "raw voxel type: " + voxelTypeNames(), [](auto& s) -> auto& { return s.load.type; }),
      field<Optional<EndianName>>(
          "loader.endian", "--endian", "raw byte order: little or big", [](auto& s) -> auto& { return s.load.endian; }),
      field<Optional<Vec3>>(
          "loader.spacing", "--spacing", "voxel spacing SX,SY,SZ (overrides the header)",
          [](auto& s) -> auto& { return s.load.spacing; }),
      field<Optional<Vec3>>(
          "loader.origin", "--origin", "world origin OX,OY,OZ (overrides the header)",
          [](auto& s) -> auto& { return s.load.origin; }),
      field<Integer<std::int64_t, 0>>(
          "loader.header_bytes", "--header-bytes", "bytes to skip at the start of a raw file",
          [](auto& s) -> auto& { return s.load.headerBytes; }),
      field<Text>(
          "loader.name", "--loader", "force a loader by name (see --list-backends)",
          [](auto& s) -> auto& { return s.load.loader; }),
      field<Text>(
          "loader.array", "--array,--grid",
          "which array (VTK), grid (OpenVDB), field (AMReX) or DICOM series to read (default: the first "
          "scalar)",
          [](auto& s) -> auto& { return s.load.array; }),
      field<Text>(
          "loader.component", "--component",
          "for multi-component arrays: an index, x/y/z/w, or magnitude (the default)",
          [](auto& s) -> auto& { return s.load.component; }),
  };
}

std::vector<SceneSetting> cameraSettings() {
  return {
      field<Number>(
          "camera.azimuth", "--azimuth", "camera azimuth in degrees",
          [](auto& s) -> auto& { return s.camera.azimuth; }),
      field<Number>(
          "camera.elevation", "--elevation", "camera elevation in degrees",
          [](auto& s) -> auto& { return s.camera.elevation; }),
      field<Degrees>(
          "camera.fov", "--fov", "vertical field of view in degrees (default 30)",
          [](auto& s) -> auto& { return s.camera.fovY; }),
      field<ProjectionName>(
          "camera.projection", "--projection", "perspective or orthographic",
          [](auto& s) -> auto& { return s.camera.projection; }),
      field<Number>(
          "camera.near", "", "", [](auto& s) -> auto& { return s.camera.nearDistance; }),
      field<Optional<Vec3>>(
          "camera.eye", "", "", [](auto& s) -> auto& { return s.camera.eye; }),
      field<Optional<Vec3>>(
          "camera.target", "", "", [](auto& s) -> auto& { return s.camera.target; }),
      field<Optional<Vec3>>(
          "camera.up", "", "", [](auto& s) -> auto& { return s.camera.up; }),
      field<Optional<Number>>(
          "camera.ortho_height", "", "", [](auto& s) -> auto& { return s.camera.orthoHeight; }),
      field<OptionalSwitch>(
          "camera.slice", "--slice",
          "look straight along the volume's thinnest axis (the default for a one-slice volume under the default "
          "orbit; false in a scene turns it off; orbits spin in its plane)",
          [](auto& s) -> auto& { return s.camera.slice; }),
  };
}

std::vector<SceneSetting> inputSettings() {
  return {
      field<Input>(
          "input", "--input", "volume file, or synthetic:NAME:SIZE[:TYPE]", [](auto& s) -> auto& { return s.input; }),
  };
}

std::vector<SceneSetting> renderSettings() {
  return {
      field<Text>(
          "backend", "--backend", "auto, reference, tbb, opencl, ... (see --list-backends)",
          [](auto& s) -> auto& { return s.backend; }),
      field<InterpolationName>(
          "interpolation", "--interpolation",
          "exact (trilinear arithmetic, default), filtered (the device's texture sampling) "
          "or nearest (no blending)",
          [](auto& s) -> auto& { return s.interpolation; }),
      imageSize(),
      field<Number>(
          "step", "--step", "sample spacing in voxels (default 1)", [](auto& s) -> auto& { return s.step; }),
      transferFunction(),
  };
}

std::vector<SceneSetting> runSettings() {
  return {
      field<Integer<int>>(
          "frames", "--frames", "render an orbit of N frames, 360/N degrees apart",
          [](auto& s) -> auto& { return s.frames; }),
      field<Integer<int>>(
          "blocks", "--blocks", "split the volume into N blocks in this process",
          [](auto& s) -> auto& { return s.blocks; }),
      field<Integer<int>>(
          "threads", "--threads", "CPU threads per rank for parallel backends (default: all cores)",
          [](auto& s) -> auto& { return s.threads; }),
      field<Number>(
          "early_termination", "--early-termination", "stop rays at this opacity (1 disables)",
          [](auto& s) -> auto& { return s.earlyTermination; }),
      field<Vec3>(
          "background", "--background", "background colour R,G,B in [0,1]",
          [](auto& s) -> auto& { return s.background; }),
      field<Path>(
          "out", "--out", "output PNG (numbered files for several frames)", [](auto& s) -> auto& { return s.out; }),
      field<Path>(
          "timings", "--timings", "write per-frame stage timings as JSON lines",
          [](auto& s) -> auto& { return s.timings; }),
      field<Text>(
          "compositor", "--compositor", "under mpiexec: a compositor --list-backends names, or auto",
          [](auto& s) -> auto& { return s.compositor; }),
      field<IntList>(
          "radix_k", "--radix-k", "radix-k factors, e.g. 4,2 (their product must be the rank count)",
          [](auto& s) -> auto& { return s.radixK; }),
      field<OptionalSwitch>(
          "compress", "--compress",
          "run-length encode transparent pixels sent between ranks (default: where the bytes saved outweigh the "
          "encoding; false in a scene turns it off)",
          [](auto& s) -> auto& { return s.compress; }),
      field<Text>(
          "wire", "--wire",
          "how partial images travel between ranks: float32, half, rgba8, or auto (the smallest within "
          "the accuracy budget)",
          [](auto& s) -> auto& { return s.wire; }),
      field<Text>(
          "shared_memory", "--shared-memory",
          "under mpiexec on one node: ranks read each other's partial images where they lie (auto, the "
          "default) or always send them (off)",
          [](auto& s) -> auto& { return s.sharedMemory; }),
      field<Switch>(
          "densify", "--densify", "render sparse or AMR data as a dense float32 volume (to compare)",
          [](auto& s) -> auto& { return s.densify; }),
      field<Text>(
          "blend_engine", "--blend-engine", "under mpiexec: where compositors blend, cpu (default) or gl",
          [](auto& s) -> auto& { return s.blendEngine; }),
      field<Text>(
          "encode_on", "--encode-on",
          "where frames are encoded: ranks (each its rows; rank 0 gets bytes, default) or root",
          [](auto& s) -> auto& { return s.encodeOn; }),
      field<Path>(
          "calibration", "--calibration",
          "a 'vl3 model calibrate' file: --compositor auto picks the model's fastest, --dry-run predicts",
          [](auto& s) -> auto& { return s.calibration; }),
      effects(),
  };
}

// The table in the CLI's order: what to read, how to read it, how to render and see it, the run.
std::vector<SceneSetting> allSettings() {
  std::vector<SceneSetting> table;
  for (const auto part : {inputSettings, loaderSettings, renderSettings, cameraSettings, runSettings})
    for (auto& setting : part()) table.push_back(std::move(setting));
  return table;
}

}  // namespace

std::string SceneSetting::group() const {
  const auto dot = key.find('.');
  return dot == std::string::npos ? "" : key.substr(0, dot);
}

std::string SceneSetting::name() const {
  const auto dot = key.find('.');
  return dot == std::string::npos ? key : key.substr(dot + 1);
}

std::string SceneSetting::flagName() const { return flag.substr(0, flag.find(',')); }

const std::vector<SceneSetting>& sceneSettings() {
  static const std::vector<SceneSetting> table = allSettings();
  return table;
}

}  // namespace vl3
