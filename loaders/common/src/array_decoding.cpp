// Array decoding shared by the VTK, NRRD and similar loaders: element conversion,
// component choice and a byte-exact count of what arrived.
#include "vl3/loaders/array_decoding.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "vl3/error.hpp"

namespace vl3 {

std::size_t elementSize(ElementType type) {
  switch (type) {
    case ElementType::Int8:
    case ElementType::UInt8:
      return 1;
    case ElementType::Int16:
    case ElementType::UInt16:
      return 2;
    case ElementType::Int32:
    case ElementType::UInt32:
    case ElementType::Float32:
      return 4;
    case ElementType::Int64:
    case ElementType::UInt64:
    case ElementType::Float64:
      break;
  }
  return 8;
}

std::string elementTypeName(ElementType type) {
  static const char* const names[] = {"int8",   "uint8", "int16",  "uint16",  "int32",
                                      "uint32", "int64", "uint64", "float32", "float64"};
  return names[static_cast<int>(type)];
}

std::optional<ElementType> elementTypeOf(VoxelType type) {
  switch (type) {
    case VoxelType::UInt8:
      return ElementType::UInt8;
    case VoxelType::Int8:
      return ElementType::Int8;
    case VoxelType::UInt16:
      return ElementType::UInt16;
    case VoxelType::Int16:
      return ElementType::Int16;
    case VoxelType::UInt32:
      return ElementType::UInt32;
    case VoxelType::Int32:
      return ElementType::Int32;
    case VoxelType::Float32:
      return ElementType::Float32;
    case VoxelType::Float64:
      break;
  }
  return ElementType::Float64;
}

namespace {

std::optional<VoxelType> storedVoxelType(ElementType type) {
  switch (type) {
    case ElementType::Int8:
      return VoxelType::Int8;
    case ElementType::UInt8:
      return VoxelType::UInt8;
    case ElementType::Int16:
      return VoxelType::Int16;
    case ElementType::UInt16:
      return VoxelType::UInt16;
    case ElementType::Int32:
      return VoxelType::Int32;
    case ElementType::UInt32:
      return VoxelType::UInt32;
    case ElementType::Float32:
      return VoxelType::Float32;
    case ElementType::Float64:
      return VoxelType::Float64;
    case ElementType::Int64:
    case ElementType::UInt64:
      break;
  }
  return std::nullopt;
}

template <class T>
double load(const std::byte* at, bool swap) {
  std::byte bytes[sizeof(T)];
  std::memcpy(bytes, at, sizeof(T));
  if (swap) std::reverse(bytes, bytes + sizeof(T));
  T value;
  std::memcpy(&value, bytes, sizeof(T));
  return static_cast<double>(value);
}

double loadElement(ElementType type, const std::byte* at, bool swap) {
  switch (type) {
    case ElementType::Int8:
      return load<std::int8_t>(at, swap);
    case ElementType::UInt8:
      return load<std::uint8_t>(at, swap);
    case ElementType::Int16:
      return load<std::int16_t>(at, swap);
    case ElementType::UInt16:
      return load<std::uint16_t>(at, swap);
    case ElementType::Int32:
      return load<std::int32_t>(at, swap);
    case ElementType::UInt32:
      return load<std::uint32_t>(at, swap);
    case ElementType::Int64:
      return load<std::int64_t>(at, swap);
    case ElementType::UInt64:
      return load<std::uint64_t>(at, swap);
    case ElementType::Float32:
      return load<float>(at, swap);
    case ElementType::Float64:
      break;
  }
  return load<double>(at, swap);
}

}  // namespace

ComponentChoice parseComponentChoice(const std::string& text, int components, const std::string& where) {
  ComponentChoice choice;
  if (text.empty()) {
    choice.magnitude = components > 1;
    return choice;
  }
  if (text == "magnitude") {
    choice.magnitude = true;
    return choice;
  }
  static const std::string letters = "xyzw";
  if (text.size() == 1 && letters.find(text[0]) != std::string::npos) {
    choice.index = static_cast<int>(letters.find(text[0]));
  } else {
    std::size_t used = 0;
    try {
      choice.index = std::stoi(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != text.size() || text.empty())
      fail(where, "--component '" + text + "': expected an index, x, y, z, w or magnitude");
  }
  if (choice.index < 0 || choice.index >= components)
    fail(where, "--component " + text + ": the array has " + std::to_string(components) + " component(s), 0 to " +
                    std::to_string(components - 1));
  return choice;
}

std::string describeChoice(const ComponentChoice& choice, int components) {
  if (components == 1) return "";
  if (choice.magnitude) return "the magnitude of " + std::to_string(components) + " components";
  return "component " + std::to_string(choice.index) + " of " + std::to_string(components);
}

VoxelType decodedVoxelType(ElementType type, const ComponentChoice& choice, int components) {
  if (choice.magnitude && components > 1) return type == ElementType::Float64 ? VoxelType::Float64 : VoxelType::Float32;
  return storedVoxelType(type).value_or(VoxelType::Float64);
}

ArrayDecoder::ArrayDecoder(const Geometry& geometry, ElementType type, Endian endian, int components,
                           const ComponentChoice& choice, std::string what)
    : volume_(geometry, decodedVoxelType(type, choice, components)),
      type_(type),
      endian_(endian),
      components_(components),
      choice_(choice),
      what_(std::move(what)),
      tuples_(checkedVoxelCount(geometry.dims, what_)) {
  if (components < 1) fail(what_, "an array needs at least one component, not " + std::to_string(components));
  direct_ = components == 1 && storedVoxelType(type).has_value();
  tuple_.reserve(static_cast<std::size_t>(components));
}

std::int64_t ArrayDecoder::bytesExpected() const {
  return tuples_ * components_ * static_cast<std::int64_t>(elementSize(type_));
}

void ArrayDecoder::tooMuch() const {
  fail(what_, "holds more values than the " + std::to_string(tuples_) + " tuples of " + std::to_string(components_) +
                  " component(s) its dimensions allow");
}

void ArrayDecoder::bytes(std::span<const std::byte> chunk) {
  if (direct_) {
    if (directBytes_ + static_cast<std::int64_t>(chunk.size()) > bytesExpected()) tooMuch();
    std::memcpy(volume_.mutableBytes() + directBytes_, chunk.data(), chunk.size());
    directBytes_ += static_cast<std::int64_t>(chunk.size());
    tuplesDone_ = directBytes_ / static_cast<std::int64_t>(elementSize(type_));
    return;
  }
  const std::size_t size = elementSize(type_);
  const bool swap = endian_ != nativeEndian();
  std::size_t at = 0;
  if (!partial_.empty()) {
    const std::size_t take = std::min(size - partial_.size(), chunk.size());
    partial_.insert(partial_.end(), chunk.begin(), chunk.begin() + static_cast<std::ptrdiff_t>(take));
    at = take;
    if (partial_.size() < size) return;
    number(loadElement(type_, partial_.data(), swap));
    partial_.clear();
  }
  for (; at + size <= chunk.size(); at += size) number(loadElement(type_, chunk.data() + at, swap));
  partial_.assign(chunk.begin() + static_cast<std::ptrdiff_t>(at), chunk.end());
}

void ArrayDecoder::number(double value) {
  if (tuplesDone_ >= tuples_) tooMuch();
  tuple_.push_back(value);
  if (static_cast<int>(tuple_.size()) == components_) emitTuple();
}

void ArrayDecoder::emitTuple() {
  double value = 0.0;
  if (choice_.magnitude && components_ > 1) {
    for (double c : tuple_) value += c * c;
    value = std::sqrt(value);
  } else {
    value = tuple_[static_cast<std::size_t>(choice_.index)];
  }
  tuple_.clear();
  const std::int64_t i = tuplesDone_++;
  dispatchVoxelType(volume_.type(), [&](auto tag) {
    using T = typename decltype(tag)::type;
    volume_.mutableVoxels<T>()[i] = static_cast<T>(value);
  });
}

Volume ArrayDecoder::finish() {
  const auto size = static_cast<std::int64_t>(elementSize(type_));
  const bool copied = directBytes_ > 0;
  const std::int64_t got =
      copied ? directBytes_ / size : tuplesDone_ * components_ + static_cast<std::int64_t>(tuple_.size());
  if ((copied && directBytes_ % size != 0) || !partial_.empty() || got != tuples_ * components_)
    fail(what_, "holds " + std::to_string(got) + " values where its dimensions need " +
                    std::to_string(tuples_ * components_) + " (" + std::to_string(tuples_) + " tuples of " +
                    std::to_string(components_) + ")");
  if (copied && endian_ != nativeEndian()) {
    auto* data = volume_.mutableBytes();
    for (std::int64_t i = 0; i < directBytes_; i += size) std::reverse(data + i, data + i + size);
  }
  return std::move(volume_);
}

void chooseArray(FileDescription& description, const ArrayInfo& array, const std::string& component,
                 const std::string& where) {
  description.chosen = array.name;
  if (array.association == "cell") description.notes.push_back("cell data: one sample at each cell centre");
  if (array.components > 1)
    description.notes.push_back(
        "read as " + describeChoice(parseComponentChoice(component, array.components, where), array.components));
}

}  // namespace vl3
