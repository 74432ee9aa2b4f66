// One client's bounded outgoing queue and its acknowledgement window.
#include "vl3/serve/outbox.hpp"

namespace vl3::serve {

void Outbox::pushText(std::string text) {
  if (texts_.size() >= kMaxQueuedTexts) {
    ++textsDropped_;
    return;
  }
  texts_.push_back(std::move(text));
}

void Outbox::offerFrame(std::shared_ptr<const OutgoingFrame> frame) {
  if (frame_) ++framesDropped_;
  frame_ = std::move(frame);
}

void Outbox::acknowledge(std::int64_t seq) {
  while (!unacknowledged_.empty() && unacknowledged_.front() <= seq) unacknowledged_.pop_front();
}

std::optional<Outbox::Item> Outbox::next() {
  if (!texts_.empty()) {
    Item item{std::move(texts_.front()), nullptr};
    texts_.pop_front();
    return item;
  }
  if (frame_ && static_cast<int>(unacknowledged_.size()) < kFramesInFlight) {
    unacknowledged_.push_back(frame_->header.at("seq").get<std::int64_t>());
    Item item{"", std::move(frame_)};
    frame_.reset();
    return item;
  }
  return std::nullopt;
}

void Outbox::clear() {
  texts_.clear();
  frame_.reset();
}

}  // namespace vl3::serve
