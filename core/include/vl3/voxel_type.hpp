// Scalar voxel types that vl3 stores natively, and the dispatch from a runtime
// type tag to a template instantiation (so each backend compiles one loop per type).
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

namespace vl3 {

enum class VoxelType : std::uint8_t { UInt8, Int8, UInt16, Int16, UInt32, Int32, Float32, Float64 };

enum class Endian : std::uint8_t { Little, Big };

std::size_t voxelSize(VoxelType type);
std::string_view voxelTypeName(VoxelType type);
std::optional<VoxelType> parseVoxelType(std::string_view name);
std::optional<Endian> parseEndian(std::string_view name);
Endian nativeEndian();
// The names accepted by parseVoxelType, for error messages.
std::string voxelTypeNames();

template <class T>
inline constexpr bool isFloatVoxel = std::is_floating_point_v<T>;

template <class F>
decltype(auto) dispatchVoxelType(VoxelType type, F&& visit) {
  switch (type) {
    case VoxelType::UInt8:
      return visit(std::type_identity<std::uint8_t>{});
    case VoxelType::Int8:
      return visit(std::type_identity<std::int8_t>{});
    case VoxelType::UInt16:
      return visit(std::type_identity<std::uint16_t>{});
    case VoxelType::Int16:
      return visit(std::type_identity<std::int16_t>{});
    case VoxelType::UInt32:
      return visit(std::type_identity<std::uint32_t>{});
    case VoxelType::Int32:
      return visit(std::type_identity<std::int32_t>{});
    case VoxelType::Float32:
      return visit(std::type_identity<float>{});
    case VoxelType::Float64:
      break;
  }
  return visit(std::type_identity<double>{});
}

}  // namespace vl3
