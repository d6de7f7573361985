#include "homeward/drivers/mission/mission_protocol.hpp"

namespace homeward::drivers::mission {

namespace mav = mavlink;

namespace {

int64_t timeout_ns(const Timing& t) { return static_cast<int64_t>(t.timeout_s * 1e9); }

// MISSION_ITEM_INT's fields from an item, and back (seq and targets are the caller's).
mav::MissionItemInt message_of(const Item& it) {
  mav::MissionItemInt m;
  m.param1 = it.param1;
  m.param2 = it.param2;
  m.param3 = it.param3;
  m.param4 = it.param4;
  m.x = it.x;
  m.y = it.y;
  m.z = it.z;
  m.command = it.command;
  m.frame = it.frame;
  m.autocontinue = it.autocontinue;
  m.mission_type = mav::kMissionTypeMission;
  return m;
}

Item item_of(const mav::MissionItemInt& m) {
  Item it;
  it.command = m.command;
  it.frame = m.frame;
  it.autocontinue = m.autocontinue;
  it.param1 = m.param1;
  it.param2 = m.param2;
  it.param3 = m.param3;
  it.param4 = m.param4;
  it.x = m.x;
  it.y = m.y;
  it.z = m.z;
  return it;
}

}  // namespace

const char* result_name(uint8_t result) {
  switch (result) {
    case kResultAccepted:
      return "accepted";
    case kResultError:
      return "error";
    case kResultUnsupportedFrame:
      return "unsupported frame";
    case kResultUnsupported:
      return "unsupported command";
    case kResultNoSpace:
      return "no space";
    case kResultInvalidSequence:
      return "invalid sequence";
    case kResultDenied:
      return "denied";
    case kResultCancelled:
      return "cancelled (no reply)";
    default:
      return "rejected";
  }
}

// ---- sender ---------------------------------------------------------------------------------

void MissionSender::start(const Mission& mission, int64_t now_ns) {
  mission_ = mission;
  active_ = true;
  requested_ = false;
  attempts_ = 0;
  items_sent_ = 0;
  result_.reset();
  last_activity_ns_ = now_ns - timeout_ns(timing_);  // the count goes out at the next poll
}

void MissionSender::send_count(Outbox& out) {
  mav::MissionCount c;
  c.count = mission_.count;
  c.target_system = target_system_;
  c.target_component = target_component_;
  c.mission_type = mav::kMissionTypeMission;
  out.put(c);
}

void MissionSender::finish(uint8_t result) {
  active_ = false;
  result_ = result;
}

void MissionSender::poll(int64_t now_ns, Outbox& out) {
  if (!active_ || now_ns - last_activity_ns_ < timeout_ns(timing_)) {
    return;
  }
  if (attempts_ > timing_.retries) {
    finish(kResultCancelled);
    return;
  }
  if (!requested_) {
    send_count(out);  // the count (or the first request) was lost
  } else if (items_sent_ == mission_.count) {
    // The last item or its ack was lost: the item again, which the receiver acks again.
    send_item(items_sent_ - 1, out);
  }
  // Otherwise the receiver re-requests what it is missing: waiting only counts the attempt.
  ++attempts_;
  last_activity_ns_ = now_ns;
}

void MissionSender::send_item(uint16_t seq, Outbox& out) {
  mav::MissionItemInt m = message_of(mission_.items[seq]);
  m.seq = seq;
  m.target_system = target_system_;
  m.target_component = target_component_;
  m.current = seq == 0 ? 1 : 0;
  out.put(m);
}

void MissionSender::on_frame(const mav::Frame& f, int64_t now_ns, Outbox& out) {
  if (!active_ || f.sysid != target_system_ || f.compid != target_component_) {
    return;
  }
  mav::MissionRequestInt req;
  mav::MissionRequest old_req;
  mav::MissionAck ack;
  const bool asked = mav::decode(f, req);
  const bool asked_old = !asked && mav::decode(f, old_req);
  if (asked_old) {
    // The same request in its older form (ArduPilot): it gets MISSION_ITEM_INT too.
    req.seq = old_req.seq;
    req.mission_type = old_req.mission_type;
  }
  if (asked || asked_old) {
    if (req.mission_type != mav::kMissionTypeMission || req.seq >= mission_.count) {
      return;
    }
    send_item(req.seq, out);
    requested_ = true;
    attempts_ = 0;
    last_activity_ns_ = now_ns;
    items_sent_ = std::max<uint16_t>(items_sent_, static_cast<uint16_t>(req.seq + 1));
  } else if (mav::decode(f, ack)) {
    if (ack.mission_type != mav::kMissionTypeMission) {
      return;
    }
    // An ACCEPTED before the last item was asked for would be a receiver's bug; the result is
    // what the receiver says either way.
    finish(ack.type);
  }
}

std::optional<uint8_t> MissionSender::take_result() {
  std::optional<uint8_t> r = result_;
  result_.reset();
  return r;
}

// ---- receiver -------------------------------------------------------------------------------

bool MissionReceiver::for_me(uint8_t system, uint8_t component) const {
  return (system == own_system_ || system == 0) && (component == own_component_ || component == 0);
}

void MissionReceiver::ack(uint8_t result, uint8_t system, uint8_t component, Outbox& out) {
  mav::MissionAck a;
  a.target_system = system;
  a.target_component = component;
  a.type = result;
  a.mission_type = mav::kMissionTypeMission;
  out.put(a);
}

void MissionReceiver::end(uint8_t result, uint8_t system, uint8_t component, Outbox& out) {
  active_ = false;
  result_ = result;
  ack(result, system, component, out);
}

void MissionReceiver::request(Outbox& out, int64_t now_ns) {
  mav::MissionRequestInt r;
  r.seq = next_;
  r.target_system = peer_system_;
  r.target_component = peer_component_;
  r.mission_type = mav::kMissionTypeMission;
  if (legacy_requests_) {
    mav::MissionRequest old;
    old.seq = r.seq;
    old.target_system = r.target_system;
    old.target_component = r.target_component;
    old.mission_type = r.mission_type;
    out.put(old);
  } else {
    out.put(r);
  }
  ++attempts_;
  last_activity_ns_ = now_ns;
}

void MissionReceiver::on_frame(const mav::Frame& f, int64_t now_ns, Outbox& out) {
  mav::MissionCount count;
  mav::MissionItemInt item;
  if (mav::decode(f, count)) {
    if (!for_me(count.target_system, count.target_component) ||
        count.mission_type != mav::kMissionTypeMission) {
      return;
    }
    if (count.count > kMaxItems) {
      end(kResultNoSpace, f.sysid, f.compid, out);
      return;
    }
    // A new count restarts the transfer (the sender's retry, or a new mission).
    peer_system_ = f.sysid;
    peer_component_ = f.compid;
    incoming_ = Mission{};
    incoming_.count = count.count;
    last_verdict_.reset();
    next_ = 0;
    attempts_ = 0;
    if (count.count == 0) {
      // An empty upload clears the mission.
      complete_ = incoming_;
      have_complete_ = true;
      end(kResultAccepted, f.sysid, f.compid, out);
      return;
    }
    active_ = true;
    request(out, now_ns);
  } else if (mav::decode(f, item)) {
    if (!active_ && last_verdict_ && f.sysid == peer_system_ && f.compid == peer_component_ &&
        incoming_.count > 0 && item.seq == incoming_.count - 1) {
      ack(*last_verdict_, f.sysid, f.compid, out);  // our ack was lost: the same answer again
      return;
    }
    if (!active_ || f.sysid != peer_system_ || f.compid != peer_component_ ||
        !for_me(item.target_system, item.target_component) ||
        item.mission_type != mav::kMissionTypeMission) {
      return;
    }
    if (item.seq != next_) {
      return;  // a duplicate or a stray: the request for next_ is repeated on the timeout
    }
    if (item.frame != mav::kFrameGlobalRelativeAltInt && item.frame != mav::kFrameMission) {
      end(kResultUnsupportedFrame, f.sysid, f.compid, out);
      return;
    }
    incoming_.items[next_] = item_of(item);
    ++next_;
    attempts_ = 0;
    if (next_ == incoming_.count) {
      const uint8_t verdict = validator_ ? validator_(incoming_) : kResultAccepted;
      if (verdict == kResultAccepted) {
        complete_ = incoming_;
        have_complete_ = true;
      }
      last_verdict_ = verdict;
      end(verdict, f.sysid, f.compid, out);
    } else {
      request(out, now_ns);
    }
  }
}

void MissionReceiver::poll(int64_t now_ns, Outbox& out) {
  if (!active_ || now_ns - last_activity_ns_ < timeout_ns(timing_)) {
    return;
  }
  if (attempts_ > timing_.retries) {
    end(kResultCancelled, peer_system_, peer_component_, out);
    return;
  }
  request(out, now_ns);  // the item (or our request) was lost
}

bool MissionReceiver::take_mission(Mission& out) {
  if (!have_complete_) {
    return false;
  }
  out = complete_;
  have_complete_ = false;
  return true;
}

std::optional<uint8_t> MissionReceiver::take_result() {
  std::optional<uint8_t> r = result_;
  result_.reset();
  return r;
}

}  // namespace homeward::drivers::mission
