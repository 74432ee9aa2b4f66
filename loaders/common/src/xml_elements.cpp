// Start tags of a whole XML file through expat's element handler, errors kept and rethrown
// once expat has returned (an exception must not cross its C frames).
#include "vl3/loaders/xml_elements.hpp"

#include <expat.h>

#include <memory>

#include "vl3/error.hpp"
#include "vl3/io.hpp"

namespace vl3 {
namespace {

struct ScanState {
  XML_Parser parser = nullptr;
  const std::function<void(const std::string&, const XmlAttributes&)>* onStart = nullptr;
  std::string error;
};

void startElement(void* data, const XML_Char* name, const XML_Char** attributes) {
  auto* state = static_cast<ScanState*>(data);
  XmlAttributes values;
  for (int i = 0; attributes[i]; i += 2) values[attributes[i]] = attributes[i + 1];
  try {
    (*state->onStart)(name, values);
  } catch (const Error& e) {
    state->error = e.what();
    XML_StopParser(state->parser, XML_FALSE);
  }
}

}  // namespace

void scanXmlElements(const std::string& path, std::int64_t largestBytes, const std::string& what,
                     const std::function<void(const std::string&, const XmlAttributes&)>& onStart) {
  if (fileSize(path) > largestBytes) fail(path, "is over " + std::to_string(largestBytes >> 20) + " MiB: not " + what);
  const std::string text = readTextFile(path);
  std::unique_ptr<XML_ParserStruct, decltype(&XML_ParserFree)> parser(XML_ParserCreate(nullptr), XML_ParserFree);
  if (!parser) fail(path, "cannot create an XML parser");
  ScanState state{parser.get(), &onStart, {}};
  XML_SetUserData(parser.get(), &state);
  XML_SetElementHandler(parser.get(), &startElement, nullptr);
  const auto status = XML_Parse(parser.get(), text.data(), static_cast<int>(text.size()), XML_TRUE);
  // The handler's error is the message (vl3::Error carries the file already).
  if (!state.error.empty()) throw Error(state.error);
  if (status != XML_STATUS_OK)
    fail(path, std::string("XML error at line ") + std::to_string(XML_GetCurrentLineNumber(parser.get())) + ": " +
                   XML_ErrorString(XML_GetErrorCode(parser.get())));
}

const std::string& xmlAttribute(const std::string& path, const XmlAttributes& attributes, const std::string& key,
                                const std::string& element) {
  const auto it = attributes.find(key);
  if (it == attributes.end()) fail(path, "<" + element + "> has no " + key + " attribute");
  return it->second;
}

}  // namespace vl3
