#include "swarmcap/io/live_input.h"

#include <cerrno>
#include <cstring>
#include <string_view>
#include <utility>

#include <unistd.h>

#include <fmt/core.h>

#include "swarmcap/util/error.h"
#include "swarmcap/util/text.h"

namespace swarmcap {

long LiveFrame::Count() const {
  long n = 0;
  for (const auto& v : views) n += static_cast<long>(v.size());
  return n;
}

LiveDetectionsReader::LiveDetectionsReader(int fd, std::string name, int num_views)
    : fd_(fd), name_(std::move(name)), num_views_(num_views), buffer_(64 * 1024) {
  SWARMCAP_CHECK(num_views >= 1);
}

bool LiveDetectionsReader::ReadLine(std::string* line) {
  line->clear();
  for (;;) {
    for (size_t i = pos_; i < end_; ++i) {
      if (buffer_[i] == '\n') {
        line->append(buffer_.data() + pos_, i - pos_);
        pos_ = i + 1;
        ++line_;
        if (!line->empty() && line->back() == '\r') line->pop_back();
        return true;
      }
    }
    line->append(buffer_.data() + pos_, end_ - pos_);
    pos_ = end_ = 0;
    if (line->size() > static_cast<size_t>(kMaxLiveLineBytes)) {
      throw InputError(name_, line_ + 1, "line", fmt::format("longer than {} bytes", kMaxLiveLineBytes));
    }
    if (eof_) {
      if (line->empty()) return false;
      ++line_;  // a last line without '\n'
      if (line->back() == '\r') line->pop_back();
      return true;
    }
    ssize_t got;
    do {
      got = ::read(fd_, buffer_.data(), buffer_.size());
    } while (got < 0 && errno == EINTR);
    if (got < 0) throw InputError(name_, line_ + 1, "line", std::string("cannot read: ") + std::strerror(errno));
    if (got == 0) eof_ = true;
    end_ = static_cast<size_t>(got);
  }
}

void LiveDetectionsReader::Close(LiveFrame* frame, int line) {
  frame->line = line;
  frame->closed = std::chrono::steady_clock::now();
  last_frame_ = frame->frame;
  ready_.push_back(std::move(*frame));
  *frame = LiveFrame{};
}

bool LiveDetectionsReader::Next(LiveFrame* out) {
  std::string line;
  while (ready_.empty()) {
    if (!ReadLine(&line)) {
      if (open_.frame < 0) return false;
      Close(&open_, 0);
      break;
    }
    const std::string_view text = Trim(line);
    if (text.empty()) {
      if (open_.frame >= 0) Close(&open_, line_);
      continue;
    }
    if (line_ == 1 && text == "frame,view,u,v") continue;  // the header
    const std::vector<std::string_view> fields = SplitDelimited(text, ',');
    const bool frame_only = fields.size() == 1 || (fields.size() == 2 && Trim(fields[1]).empty());
    if (!frame_only && fields.size() != 4) {
      throw InputError(name_, line_, "frame",
                       fmt::format("expected 'frame,view,u,v' or a frame number alone, got {} fields: {}",
                                   fields.size(), QuoteInput(text)));
    }
    const long frame = ParseInt(Trim(fields[0]), SourceLocation{name_, line_, "frame"}, "a frame number (integer >= 0)");
    if (frame < 0) throw InputError(name_, line_, "frame", fmt::format("frame {} is negative", frame));
    if (frame != open_.frame) {
      if (frame <= last_frame_) {
        throw InputError(name_, line_, "frame",
                         fmt::format("frame {} comes after frame {} was closed (frames never go back)", frame,
                                     last_frame_));
      }
      if (open_.frame >= 0) {
        if (frame < open_.frame) {
          throw InputError(name_, line_, "frame",
                           fmt::format("frame {} comes after frame {} (frames never go back)", frame, open_.frame));
        }
        Close(&open_, line_);
      }
      if (last_frame_ >= 0 && frame - last_frame_ - 1 > kMaxLiveFrameGap) {
        throw InputError(name_, line_, "frame",
                         fmt::format("frame {} follows frame {}: more than {} frames skipped", frame, last_frame_,
                                     kMaxLiveFrameGap));
      }
      if (last_frame_ >= 0) {
        for (long long g = last_frame_ + 1; g < frame; ++g) {
          LiveFrame gap;
          gap.frame = g;
          gap.views.assign(num_views_, {});
          Close(&gap, line_);
        }
      }
      open_.frame = frame;
      open_.views.assign(num_views_, {});
    }
    if (frame_only) {
      Close(&open_, line_);
      continue;
    }
    const long view = ParseInt(Trim(fields[1]), SourceLocation{name_, line_, "view"}, "a view id (integer)");
    if (view < 0 || view >= num_views_) {
      throw InputError(name_, line_, "view",
                       fmt::format("view {} is not one of the {} cameras (0..{})", view, num_views_, num_views_ - 1));
    }
    const double u = ParseDouble(Trim(fields[2]), SourceLocation{name_, line_, "u"}, "a pixel coordinate");
    const double v = ParseDouble(Trim(fields[3]), SourceLocation{name_, line_, "v"}, "a pixel coordinate");
    if (open_.Count() >= kMaxLiveDetectionsPerFrame) {
      throw InputError(name_, line_, "frame",
                       fmt::format("frame {} has more than {} detections", frame, kMaxLiveDetectionsPerFrame));
    }
    open_.views[view].emplace_back(u, v);
  }
  *out = std::move(ready_.front());
  ready_.pop_front();
  return true;
}

}  // namespace swarmcap
