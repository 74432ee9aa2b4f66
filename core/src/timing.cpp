// Stage timer: wall-clock seconds per stage (steady clock) and counters.
// Backends finish their device work before a stage's scope closes.
#include "vl3/timing.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "vl3/error.hpp"

namespace vl3 {

StageTimer::Scope::Scope(StageTimer& timer, std::string_view stage)
    : timer_(timer), stage_(stage), start_(std::chrono::steady_clock::now()) {}

StageTimer::Scope::~Scope() {
  const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start_;
  timer_.add(stage_, elapsed.count());
}

void StageTimer::add(std::string_view stage, double seconds) {
  if (std::find(kStageNames.begin(), kStageNames.end(), stage) == kStageNames.end())
    throw Error("internal: unknown timing stage '" + std::string(stage) + "'");
  auto it = stages_.find(stage);
  if (it == stages_.end()) it = stages_.emplace(std::string(stage), 0.0).first;
  it->second += seconds;
}

void StageTimer::count(std::string_view counter, double amount) {
  auto it = counters_.find(counter);
  if (it == counters_.end()) it = counters_.emplace(std::string(counter), 0.0).first;
  it->second += amount;
}

void StageTimer::merge(const StageTimer& other) {
  for (const auto& [stage, seconds] : other.stages_) add(stage, seconds);
  for (const auto& [name, amount] : other.counters_) count(name, amount);
}

double StageTimer::seconds(std::string_view stage) const {
  const auto it = stages_.find(stage);
  return it == stages_.end() ? 0.0 : it->second;
}

double StageTimer::counter(std::string_view name) const {
  const auto it = counters_.find(name);
  return it == counters_.end() ? 0.0 : it->second;
}

double StageTimer::total() const {
  double sum = 0.0;
  for (const auto& [stage, seconds] : stages_) sum += seconds;
  return sum;
}

nlohmann::json StageTimer::stagesJson() const {
  nlohmann::json json = nlohmann::json::object();
  for (const auto name : kStageNames) json[std::string(name)] = seconds(name);
  return json;
}

double medianOf(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half), values.end());
  const double upper = values[half];
  if (values.size() % 2) return upper;
  // The lower middle value is the largest of the half below.
  return 0.5 * (*std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(half)) + upper);
}

}  // namespace vl3
