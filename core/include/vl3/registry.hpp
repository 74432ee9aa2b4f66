// One Registry pattern for backends, loaders and (later) compositors: name,
// priority, availability probe, factory, summary. Filled by the generated registerAll().
#pragma once
#include <algorithm>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "vl3/component_settings.hpp"
#include "vl3/compositor.hpp"
#include "vl3/error.hpp"
#include "vl3/loader.hpp"
#include "vl3/renderer.hpp"

namespace vl3 {

struct NoOptions {};

// An availability probe for Registry entries: runs `check` once per process (it throws
// vl3::Error saying why the entry cannot run) and answers from that ever after.
inline std::function<bool(std::string&)> probeOnce(std::function<void()> check) {
  auto reason = std::make_shared<std::optional<std::string>>();
  return [reason, check = std::move(check)](std::string& whyNot) {
    if (!*reason) {
      try {
        check();
        *reason = std::string();
      } catch (const Error& e) {
        *reason = std::string(e.what());
      }
    }
    whyNot = **reason;
    return whyNot.empty();
  };
}

// Options is what a factory is given (backends: the device choice).
template <class Product, class Options = NoOptions>
class Registry {
 public:
  struct Entry {
    std::string name;
    int priority = 0;  // "auto" picks the available entry with the highest priority
    std::string summary;
    std::function<bool(std::string& whyNot)> available = [](std::string&) { return true; };
    std::function<std::unique_ptr<Product>(const Options&)> factory;
    // Extra lines for --list-backends (the devices a device backend found).
    std::function<std::vector<std::string>()> details;
    std::string cmakeOption;  // set for entries that were not compiled in
    bool compiled = true;
  };

  void add(Entry entry) { entries_.push_back(std::move(entry)); }
  // The common case: always available, made from the options or by default construction.
  template <class Impl>
  void addType(std::string name, int priority, std::string summary) {
    Entry entry;
    entry.name = std::move(name);
    entry.priority = priority;
    entry.summary = std::move(summary);
    entry.factory = [](const Options& options) -> std::unique_ptr<Product> {
      if constexpr (std::is_constructible_v<Impl, const Options&>)
        return std::make_unique<Impl>(options);
      else
        return std::make_unique<Impl>();
    };
    add(std::move(entry));
  }
  void addNotCompiled(const std::string& name, const std::string& option, const std::string& reason) {
    Entry entry;
    entry.name = name;
    entry.summary = reason;
    entry.cmakeOption = option;
    entry.compiled = false;
    entry.available = [name, option, reason](std::string& whyNot) {
      whyNot = "not compiled in (" + reason + "); reconfigure with -D" + option + "=ON";
      return false;
    };
    entries_.push_back(std::move(entry));
  }

  const Entry* find(const std::string& name) const {
    for (const auto& entry : entries_)
      if (entry.name == name) return &entry;
    return nullptr;
  }

  // Highest priority first.
  std::vector<const Entry*> entries() const {
    std::vector<const Entry*> sorted;
    for (const auto& entry : entries_) sorted.push_back(&entry);
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const Entry* a, const Entry* b) { return a->priority > b->priority; });
    return sorted;
  }

  // The names of the entries available in this build, highest priority first.
  std::vector<std::string> availableNames() const {
    std::vector<std::string> names;
    std::string ignored;
    for (const auto* entry : entries())
      if (entry->available(ignored)) names.push_back(entry->name);
    return names;
  }

  std::string names() const {
    std::string list;
    for (const auto* entry : entries()) list += (list.empty() ? "" : ", ") + entry->name;
    return list;
  }

  // Resolves "auto" to the best available entry; throws vl3::Error saying why a
  // named entry is unknown or unavailable.
  const Entry& resolve(const std::string& name, const std::string& kind) const {
    if (name == "auto") {
      std::string ignored;
      for (const auto* entry : entries())
        if (entry->available(ignored)) return *entry;
      fail(kind, "no " + kind + " is available in this build");
    }
    const Entry* entry = find(name);
    if (!entry) fail(kind, "unknown " + kind + " '" + name + "' (known: " + names() + ")");
    std::string whyNot;
    if (!entry->available(whyNot)) fail(kind, kind + " '" + name + "' is not available: " + whyNot);
    return *entry;
  }

  std::unique_ptr<Product> create(const std::string& name, const std::string& kind, const Options& options = {}) const {
    return resolve(name, kind).factory(options);
  }

 private:
  std::vector<Entry> entries_;
};

using BackendRegistry = Registry<Renderer, BackendOptions>;
using LoaderRegistry = Registry<Loader>;
using CompositorRegistry = Registry<Compositor, ComponentSettings>;  // made with their own settings
using BlenderRegistry = Registry<BlendEngine, BackendOptions>;

struct Registries {
  BackendRegistry backends;
  LoaderRegistry loaders;
  CompositorRegistry compositors;
  BlenderRegistry blenders;  // blend engines for the compositors ("cpu", "gl")
  SettingSpecs settings;     // every component's own settings, compiled in or not
  ExchangeShapes exchanges;  // every compositor's exchange as the model costs it, compiled in or not
};

// Generated from the enabled CMake options (cmake/register_all.cpp.in).
void registerAll(Registries& registries);
// The registries of this build, filled once by registerAll().
const Registries& builtinRegistries();

}  // namespace vl3
