// Voxel type names, sizes and parsing (the names are those of the --type flag).
// Aliases from NRRD and MetaImage are mapped by their own loaders.
#include "vl3/voxel_type.hpp"

#include <array>
#include <bit>

namespace vl3 {
namespace {
struct TypeInfo {
  VoxelType type;
  std::string_view name;
  std::size_t size;
};
constexpr std::array<TypeInfo, 8> kTypes = {{{VoxelType::UInt8, "uint8", 1},
                                             {VoxelType::Int8, "int8", 1},
                                             {VoxelType::UInt16, "uint16", 2},
                                             {VoxelType::Int16, "int16", 2},
                                             {VoxelType::UInt32, "uint32", 4},
                                             {VoxelType::Int32, "int32", 4},
                                             {VoxelType::Float32, "float32", 4},
                                             {VoxelType::Float64, "float64", 8}}};
}  // namespace

std::size_t voxelSize(VoxelType type) { return kTypes[static_cast<std::size_t>(type)].size; }

std::string_view voxelTypeName(VoxelType type) { return kTypes[static_cast<std::size_t>(type)].name; }

std::optional<VoxelType> parseVoxelType(std::string_view name) {
  for (const auto& info : kTypes)
    if (info.name == name) return info.type;
  if (name == "float") return VoxelType::Float32;
  if (name == "double") return VoxelType::Float64;
  return std::nullopt;
}

std::string voxelTypeNames() {
  std::string names;
  for (const auto& info : kTypes) names += (names.empty() ? "" : ", ") + std::string(info.name);
  return names;
}

std::optional<Endian> parseEndian(std::string_view name) {
  if (name == "little") return Endian::Little;
  if (name == "big") return Endian::Big;
  return std::nullopt;
}

Endian nativeEndian() { return std::endian::native == std::endian::little ? Endian::Little : Endian::Big; }

}  // namespace vl3
