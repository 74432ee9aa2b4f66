// The start tags of a small XML file, read with expat: what the index-file loaders (.vthb,
// .vvd) need, each error naming the file and, for malformed XML, the line.
#pragma once
#include <cstdint>
#include <functional>
#include <map>
#include <string>

namespace vl3 {

using XmlAttributes = std::map<std::string, std::string>;

// Calls `onStart(name, attributes)` for every element of `path` in document order. A vl3 Error
// thrown by `onStart` stops the parse and is rethrown as is. Files over `largestBytes` are
// refused as not being the index file `what` names.
void scanXmlElements(const std::string& path, std::int64_t largestBytes, const std::string& what,
                     const std::function<void(const std::string&, const XmlAttributes&)>& onStart);

// The attribute `key` of `element`, or an error naming both.
const std::string& xmlAttribute(const std::string& path, const XmlAttributes& attributes, const std::string& key,
                                const std::string& element);

}  // namespace vl3
