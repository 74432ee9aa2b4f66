// Decoding of the arrays that file formats store: element types beyond vl3's voxel types,
// interleaved components, and the choice of one component or the magnitude, streamed.
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "vl3/loader.hpp"
#include "vl3/volume.hpp"

namespace vl3 {

// What files store per component; 64-bit integers become Float64 voxels.
enum class ElementType : std::uint8_t { Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64, UInt64, Float32, Float64 };
std::size_t elementSize(ElementType type);
std::string elementTypeName(ElementType type);
std::optional<ElementType> elementTypeOf(VoxelType type);

// One component by index, or the Euclidean magnitude over all of them.
struct ComponentChoice {
  bool magnitude = false;
  int index = 0;
};
// From --component: "" (the only component; the magnitude when there are several), an
// index, "x"/"y"/"z"/"w", or "magnitude". `where` names the array in errors.
ComponentChoice parseComponentChoice(const std::string& text, int components, const std::string& where);
std::string describeChoice(const ComponentChoice& choice, int components);
// The voxel type a decoded array gets.
VoxelType decodedVoxelType(ElementType type, const ComponentChoice& choice, int components);

// Streams an array's bytes (any chunking) or numbers into a volume, one tuple of
// `components` elements per voxel; finish() checks that every voxel was filled.
class ArrayDecoder {
 public:
  ArrayDecoder(const Geometry& geometry, ElementType type, Endian endian, int components, const ComponentChoice& choice,
               std::string what);
  void bytes(std::span<const std::byte> chunk);
  void number(double value);
  bool full() const { return tuplesDone_ == tuples_; }
  std::int64_t tuples() const { return tuples_; }
  std::int64_t bytesExpected() const;
  Volume finish();

 private:
  void tooMuch() const;
  void emitTuple();
  Volume volume_;
  ElementType type_;
  Endian endian_;
  int components_;
  ComponentChoice choice_;
  std::string what_;
  bool direct_ = false;  // one component of a type vl3 stores: bytes copied as they come
  std::int64_t tuples_ = 0, tuplesDone_ = 0, directBytes_ = 0;
  std::vector<std::byte> partial_;
  std::vector<double> tuple_;
};

// Records `array` as the one a loader reads, with how it is read: at cell centres for cell
// data, and which component (from --component) for several.
void chooseArray(FileDescription& description, const ArrayInfo& array, const std::string& component,
                 const std::string& where);

}  // namespace vl3
