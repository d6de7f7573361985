#include "homeward/perception/map_store.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string_view>

#include "map.pb.h"

namespace homeward::perception {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[4] = {'H', 'W', 'M', '1'};
constexpr std::size_t kHeader = 12;
constexpr uint32_t kMaxRecord = 64u << 20;

std::array<uint32_t, 256> crc_table() {
  std::array<uint32_t, 256> t{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int k = 0; k < 8; ++k) {
      c = (c & 1) != 0 ? 0x82F63B78u ^ (c >> 1) : c >> 1;  // CRC-32C, reflected polynomial
    }
    t[i] = c;
  }
  return t;
}

void put_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
}
uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

void to_proto(const Transform& T, map::Pose* p) {
  const Eigen::Quaterniond q = T.quaternion();
  p->set_x(T.r().x());
  p->set_y(T.r().y());
  p->set_z(T.r().z());
  p->set_qx(q.x());
  p->set_qy(q.y());
  p->set_qz(q.z());
  p->set_qw(q.w());
}

bool from_proto(const map::Pose& p, Transform& T) {
  const Eigen::Quaterniond q(p.qw(), p.qx(), p.qy(), p.qz());
  // Written as "not within" so that a NaN, which compares false with everything, fails too.
  if (!(std::abs(q.norm() - 1.0) <= 1e-6) || !std::isfinite(p.x()) || !std::isfinite(p.y()) ||
      !std::isfinite(p.z())) {
    return false;
  }
  T = Transform(q, Eigen::Vector3d(p.x(), p.y(), p.z()));
  return true;
}

// What is impossible in a vertex record that passed its CRC (a writer's bug, memory corruption
// before the checksum was taken): empty if nothing.
std::string invalid_content(const map::Vertex& v) {
  const int type = v.descriptor_type();
  if (type != CV_8U && type != CV_32F) {
    return "descriptor type " + std::to_string(type) + " is neither binary (CV_8U) nor float";
  }
  if (v.descriptor_cols() < 0 || v.descriptor_cols() > 512 ||
      (v.landmarks_size() > 0 && v.descriptor_cols() == 0)) {
    return "descriptor width " + std::to_string(v.descriptor_cols()) + " is outside 1..512";
  }
  const auto finite = [](double x) { return std::isfinite(x); };
  for (int i = 0; i < v.landmarks_size(); ++i) {
    const auto& l = v.landmarks(i);
    bool ok = finite(l.x()) && finite(l.y()) && finite(l.z()) && finite(l.u()) && finite(l.v()) &&
              (l.from_motion() || finite(l.u_right())) && l.octave() >= 0 && l.octave() < 32;
    for (int k = 0; ok && k < l.covariance_size(); ++k) {
      ok = finite(l.covariance(k));
    }
    if (!ok) {
      return "landmark " + std::to_string(i) + " has a non-finite number or an impossible octave";
    }
  }
  return "";
}

std::string invalid_content(const map::Edge& e) {
  for (int k = 0; k < e.covariance_size(); ++k) {
    if (!std::isfinite(e.covariance(k))) {
      return "a non-finite covariance";
    }
  }
  return "";
}

// The landmarks of a vertex record whose content invalid_content() has passed.
std::shared_ptr<StereoLandmarks> landmarks_from(const map::Vertex& v, std::string& problem) {
  auto lm = std::make_shared<StereoLandmarks>();
  const int n = v.landmarks_size();
  lm->descriptors = cv::Mat(n, v.descriptor_cols(), v.descriptor_type());
  const std::size_t row_bytes = lm->descriptors.cols * lm->descriptors.elemSize();
  for (int i = 0; i < n; ++i) {
    const auto& l = v.landmarks(i);
    if (l.covariance_size() != 9 || l.feature_descriptor().size() != row_bytes) {
      problem = "landmark " + std::to_string(i) + " is malformed";
      return nullptr;
    }
    lm->points.emplace_back(l.x(), l.y(), l.z());
    Eigen::Matrix3d c;
    for (int k = 0; k < 9; ++k) c(k / 3, k % 3) = l.covariance(k);
    lm->covariances.push_back(c);
    lm->left_px.emplace_back(l.u(), l.v());
    lm->right_u.push_back(l.u_right());
    lm->octave.push_back(l.octave());
    lm->from_motion.push_back(l.from_motion() ? 1 : 0);
    if (l.from_motion()) {
      lm->right_u.back() = std::numeric_limits<double>::quiet_NaN();
    }
    std::memcpy(lm->descriptors.ptr(i), l.feature_descriptor().data(), row_bytes);
  }
  return lm;
}

// Reads one record at offset; returns false with problem set when it is bad.
bool read_record(std::ifstream& in, uint64_t offset, uint64_t file_size, map::Record& record,
                 uint64_t& next, std::string& problem, bool& torn) {
  torn = false;
  if (offset + kHeader > file_size) {
    problem = "record header cut short";
    torn = true;
    return false;
  }
  uint8_t header[kHeader];
  in.seekg(static_cast<std::streamoff>(offset));
  in.read(reinterpret_cast<char*>(header), kHeader);
  if (std::memcmp(header, kMagic, 4) != 0) {
    problem = "no record marker";
    return false;
  }
  const uint32_t length = get_u32(header + 4);
  const uint32_t crc = get_u32(header + 8);
  if (length > kMaxRecord) {
    problem = "implausible record length " + std::to_string(length);
    return false;
  }
  if (offset + kHeader + length > file_size) {
    problem = "record cut short (" + std::to_string(file_size - offset - kHeader) + " of " +
              std::to_string(length) + " bytes)";
    torn = true;
    return false;
  }
  std::string payload(length, '\0');
  in.read(payload.data(), length);
  next = offset + kHeader + length;
  if (crc32c(reinterpret_cast<const uint8_t*>(payload.data()), length) != crc) {
    problem = "checksum mismatch";
    return false;
  }
  if (!record.ParseFromString(payload)) {
    problem = "not a valid map record";
    return false;
  }
  return true;
}

// The offset of the first whole, checksummed record at or after from; size if there is none.
// The segment is read in fixed windows (a damaged segment of a long route is hundreds of MB;
// reading the rest of it into one string would hold all of it in RAM), each overlapping the
// last by the marker's length, so that a marker across a window's edge is found.
uint64_t scan_for_record(std::ifstream& in, uint64_t from, uint64_t size) {
  constexpr std::size_t kWindow = 1 << 20;
  constexpr std::size_t kOverlap = sizeof(kMagic) - 1;
  std::string data(kWindow, '\0');
  for (uint64_t start = from; start < size; start += kWindow - kOverlap) {
    const std::size_t n = static_cast<std::size_t>(std::min<uint64_t>(kWindow, size - start));
    in.clear();
    in.seekg(static_cast<std::streamoff>(start));
    in.read(data.data(), static_cast<std::streamsize>(n));
    const std::string_view window(data.data(), n);
    for (std::size_t i = window.find(std::string_view(kMagic, 4)); i != std::string_view::npos;
         i = window.find(std::string_view(kMagic, 4), i + 1)) {
      map::Record record;
      uint64_t next = 0;
      std::string problem;
      bool torn = false;
      in.clear();
      if (read_record(in, start + i, size, record, next, problem, torn)) {
        return start + i;
      }
    }
    if (n < kWindow) {
      break;
    }
  }
  return size;
}

}  // namespace

uint32_t crc32c(const uint8_t* data, std::size_t n, uint32_t crc) {
  static const auto table = crc_table();
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) {
    crc = table[(crc ^ data[i]) & 0xFF] ^ (crc >> 8);
  }
  return ~crc;
}

bool fsync_directory(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    return false;
  }
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

// A segment's number from its file name: "graph-" decimal digits ".log", at least four digits
// (zero-padded below 10000, as segment_name writes them), with no ceiling but uint32's. A name
// segment_name would not write ("graph-00001.log") is not a segment, so that no number has two
// files.
std::optional<uint32_t> segment_number(const std::string& name) {
  constexpr std::string_view kPrefix = "graph-";
  constexpr std::string_view kSuffix = ".log";
  if (name.size() < kPrefix.size() + 4 + kSuffix.size() ||
      name.compare(0, kPrefix.size(), kPrefix) != 0 ||
      name.compare(name.size() - kSuffix.size(), kSuffix.size(), kSuffix) != 0) {
    return std::nullopt;
  }
  const std::string digits =
      name.substr(kPrefix.size(), name.size() - kPrefix.size() - kSuffix.size());
  if (digits.size() > 10 ||
      !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  const uint64_t n = std::stoull(digits);
  if (n > std::numeric_limits<uint32_t>::max() ||
      fs::path(MapStore::segment_name("", static_cast<uint32_t>(n))).filename() != name) {
    return std::nullopt;
  }
  return static_cast<uint32_t>(n);
}

std::vector<uint32_t> segment_numbers(const std::string& dir) {
  std::vector<uint32_t> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (const auto n = segment_number(e.path().filename().string())) {
      out.push_back(*n);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string MapStore::segment_name(const std::string& dir, uint32_t segment) {
  char name[32];
  std::snprintf(name, sizeof(name), "graph-%04u.log", segment);
  return (fs::path(dir) / name).string();
}

MapStore::MapStore(const std::string& dir, std::function<void(const MapDurability&)> on_durable)
    : dir_(dir), on_durable_(std::move(on_durable)) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    throw std::runtime_error(dir + ": cannot create the map directory: " + ec.message());
  }
  // After the last segment, even when an earlier one is missing: a number is never reused.
  const auto existing = segment_numbers(dir);
  if (!existing.empty() && existing.back() == std::numeric_limits<uint32_t>::max()) {
    throw std::runtime_error(dir + ": the map has used every segment number (its last is " +
                             segment_name(dir, existing.back()) + "); copy it into a new map");
  }
  segment_ = existing.empty() ? 0 : existing.back() + 1;
  path_ = segment_name(dir, segment_);
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(path_ + ": cannot create: " + std::strerror(errno));
  }
  if (!fsync_directory(dir)) {
    const int err = errno;
    ::close(fd_);
    throw std::runtime_error(dir + ": cannot fsync the map directory: " + std::strerror(err));
  }
  durable_.segment = segment_;
  writer_ = std::thread([this] { flush_loop(); });
}

MapStore::~MapStore() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  written_cv_.notify_one();
  writer_.join();  // flushes what is left first
  ::close(fd_);
}

// The writer thread: one fdatasync for everything written since the last, so a burst of
// records (a keyframe's vertex, its edge, a window's refined edges) costs one flush, off the
// frame thread.
void MapStore::flush_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    written_cv_.wait(lock, [&] {
      return stop_ || (flush_error_.empty() && written_records_ > durable_.records);
    });
    if (written_records_ == durable_.records || !flush_error_.empty()) {
      return;  // stopping, with nothing (more) that can be flushed
    }
    MapDurability target{segment_, written_records_, written_bytes_};
    lock.unlock();
    const bool ok = ::fdatasync(fd_) == 0;
    const int err = errno;
    lock.lock();
    if (!ok) {
      // The kernel may have dropped the dirty pages (a failed fsync is not retried, see
      // PostgreSQL's "fsyncgate"): nothing after the last durable record is trusted, and the
      // caller hears it at its next append.
      flush_error_ = path_ + ": flushing map records failed: " + std::strerror(err);
      durable_cv_.notify_all();
      continue;
    }
    durable_ = target;
    durable_cv_.notify_all();
    if (on_durable_) {
      lock.unlock();
      on_durable_(target);
      lock.lock();
    }
  }
}

MapDurability MapStore::durability() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return durable_;
}

void MapStore::sync() {
  std::unique_lock<std::mutex> lock(mutex_);
  durable_cv_.wait(lock,
                   [&] { return durable_.records == written_records_ || !flush_error_.empty(); });
  if (!flush_error_.empty()) {
    throw std::runtime_error(flush_error_);
  }
}

void MapStore::append(const std::string& payload, uint64_t& record_offset) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!flush_error_.empty()) {
      throw std::runtime_error(flush_error_);
    }
  }
  std::string buffer(kHeader + payload.size(), '\0');
  auto* p = reinterpret_cast<uint8_t*>(buffer.data());
  std::memcpy(p, kMagic, 4);
  put_u32(p + 4, static_cast<uint32_t>(payload.size()));
  put_u32(p + 8, crc32c(reinterpret_cast<const uint8_t*>(payload.data()), payload.size()));
  std::memcpy(p + kHeader, payload.data(), payload.size());
  std::size_t done = 0;
  while (done < buffer.size()) {
    const ssize_t w = ::write(fd_, buffer.data() + done, buffer.size() - done);
    if (w < 0 && errno == EINTR) {
      continue;
    }
    if (w <= 0) {
      const int err = errno;
      // Cut the partial record away: the segment stays a sequence of whole records.
      if (::ftruncate(fd_, static_cast<off_t>(offset_)) == 0) {
        ::lseek(fd_, static_cast<off_t>(offset_), SEEK_SET);
      }
      throw std::runtime_error(path_ + ": writing a map record failed: " + std::strerror(err));
    }
    done += static_cast<std::size_t>(w);
  }
  record_offset = offset_;
  offset_ += buffer.size();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    written_bytes_ = offset_;
    ++written_records_;
  }
  written_cv_.notify_one();
}

RecordLocation MapStore::append_vertex(const Vertex& v, const StereoLandmarks& lm) {
  map::Record record;
  auto* pv = record.mutable_vertex();
  pv->set_id(v.id);
  pv->set_t_ns(v.t_ns);
  to_proto(v.T_sensor_vehicle, pv->mutable_t_sensor_vehicle());
  pv->set_privileged(v.privileged);
  if (v.T_local_vehicle) {
    to_proto(*v.T_local_vehicle, pv->mutable_t_local_vehicle());
    pv->set_has_navigation(true);
  }
  pv->set_descriptor_type(lm.descriptors.type());
  pv->set_descriptor_cols(lm.descriptors.cols);
  const std::size_t row_bytes = lm.descriptors.cols * lm.descriptors.elemSize();
  for (std::size_t i = 0; i < lm.size(); ++i) {
    auto* l = pv->add_landmarks();
    l->set_x(lm.points[i].x());
    l->set_y(lm.points[i].y());
    l->set_z(lm.points[i].z());
    for (int k = 0; k < 9; ++k) l->add_covariance(lm.covariances[i](k / 3, k % 3));
    l->set_u(static_cast<float>(lm.left_px[i].x()));
    l->set_v(static_cast<float>(lm.left_px[i].y()));
    l->set_u_right(static_cast<float>(lm.right_u[i]));
    l->set_octave(lm.octave[i]);
    l->set_from_motion(!lm.stereo(i));
    l->set_feature_descriptor(lm.descriptors.ptr(static_cast<int>(i)), row_bytes);
  }
  RecordLocation loc;
  append(record.SerializeAsString(), loc.offset);
  loc.segment = segment_;
  loc.valid = true;
  return loc;
}

void MapStore::append_edge(const Edge& e) {
  map::Record record;
  auto* pe = record.mutable_edge();
  pe->set_from_id(e.from);
  pe->set_to_id(e.to);
  to_proto(e.T_to_from, pe->mutable_t_to_from());
  for (int k = 0; k < 36; ++k) pe->add_covariance(e.covariance(k / 6, k % 6));
  pe->set_privileged(e.privileged);
  pe->set_type(e.type == EdgeType::kTemporal ? map::Edge::TEMPORAL : map::Edge::SPATIAL);
  uint64_t unused = 0;
  append(record.SerializeAsString(), unused);
}

MapLoadReport MapStore::load(const std::string& dir, PoseGraph& graph, bool keep_landmarks) {
  MapLoadReport report;
  std::vector<map::Edge> edges;
  uint32_t expected = 0;
  for (const uint32_t segment : segment_numbers(dir)) {
    if (expected < segment) {
      report.problems.push_back(
          segment == expected + 1
              ? segment_name(dir, expected) + " is missing; the later segments are loaded"
              : segment_name(dir, expected) + " to " + segment_name(dir, segment - 1) + " (" +
                    std::to_string(segment - expected) +
                    " segments) are missing; the later segments are loaded");
    }
    expected = segment + 1;
    const std::string path = segment_name(dir, segment);
    std::error_code ec;
    // A FIFO would block the read, a directory cannot be read: either is reported and skipped.
    if (!fs::is_regular_file(path, ec)) {
      report.problems.push_back(path + " is not a regular file; skipped");
      continue;
    }
    const uint64_t size = fs::file_size(path, ec);
    std::ifstream in(path, std::ios::binary);
    if (ec || !in) {
      report.problems.push_back(path + " cannot be read" + (ec ? ": " + ec.message() : "") +
                                "; skipped");
      continue;
    }
    ++report.segments;
    report.records_by_segment[segment] = 0;
    uint64_t offset = 0;
    while (offset < size) {
      map::Record record;
      uint64_t next = offset;
      std::string problem;
      bool torn = false;
      if (!read_record(in, offset, size, record, next, problem, torn)) {
        report.problems.push_back(path + " at byte " + std::to_string(offset) + ": " + problem);
        if (torn || next == offset) {
          // The framing is lost here: find the next marker whose record checks out.
          const uint64_t resume = scan_for_record(in, offset + 1, size);
          if (resume >= size) {
            report.torn_tail = report.torn_tail || torn;
            break;
          }
          report.problems.back() += "; loading resumes at byte " + std::to_string(resume);
          offset = resume;
          continue;
        }
        offset = next;  // a whole record with bad content: skip just it
        continue;
      }
      ++report.records_by_segment[segment];
      if (record.has_vertex()) {
        const auto& pv = record.vertex();
        Vertex v;
        v.id = pv.id();
        v.t_ns = pv.t_ns();
        v.privileged = pv.privileged();
        v.landmark_count = static_cast<std::size_t>(pv.landmarks_size());
        v.location = RecordLocation{segment, offset, true};
        std::string bad;
        Transform T_local_vehicle;
        if (pv.has_navigation() && from_proto(pv.t_local_vehicle(), T_local_vehicle)) {
          v.T_local_vehicle = T_local_vehicle;
        }
        const std::string impossible = invalid_content(pv);
        if (!impossible.empty()) {
          report.problems.push_back(path + " at byte " + std::to_string(offset) + ": vertex " +
                                    std::to_string(v.id) + ": " + impossible + "; skipped");
        } else if (pv.has_navigation() && !v.T_local_vehicle) {
          report.problems.push_back(path + " at byte " + std::to_string(offset) + ": vertex " +
                                    std::to_string(v.id) +
                                    " has an invalid navigation pose; skipped");
        } else if (!from_proto(pv.t_sensor_vehicle(), v.T_sensor_vehicle)) {
          report.problems.push_back(path + " at byte " + std::to_string(offset) + ": vertex " +
                                    std::to_string(v.id) + " has an invalid T_sensor_vehicle");
        } else if (keep_landmarks && !(v.landmarks = landmarks_from(pv, bad))) {
          report.problems.push_back(path + " at byte " + std::to_string(offset) + ": vertex " +
                                    std::to_string(v.id) + ": " + bad);
        } else {
          graph.add_vertex(std::move(v));
          ++report.vertices;
        }
      } else if (record.has_edge()) {
        edges.push_back(record.edge());
      }
      offset = next;
    }
  }
  for (const auto& pe : edges) {
    Edge e;
    e.from = pe.from_id();
    e.to = pe.to_id();
    e.privileged = pe.privileged();
    e.type = pe.type() == map::Edge::TEMPORAL ? EdgeType::kTemporal : EdgeType::kSpatial;
    if (!from_proto(pe.t_to_from(), e.T_to_from) || pe.covariance_size() != 36 ||
        !invalid_content(pe).empty() || !graph.has_vertex(e.from) || !graph.has_vertex(e.to)) {
      report.problems.push_back(dir + ": edge " + std::to_string(e.from) + " -> " +
                                std::to_string(e.to) + " is invalid or joins a missing vertex");
      continue;
    }
    for (int k = 0; k < 36; ++k) e.covariance(k / 6, k % 6) = pe.covariance(k);
    graph.add_edge(e);  // a later record of the same edge (a refinement) replaces the earlier
  }
  report.edges = graph.edge_count();
  return report;
}

std::shared_ptr<const StereoLandmarks> MapStore::load_landmarks(const std::string& dir,
                                                                const RecordLocation& loc) {
  const std::string path = segment_name(dir, loc.segment);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error(path + ": cannot be read");
  }
  map::Record record;
  uint64_t next = 0;
  std::string problem;
  bool torn = false;
  if (!read_record(in, loc.offset, fs::file_size(path), record, next, problem, torn) ||
      !record.has_vertex()) {
    throw std::runtime_error(path + " at byte " + std::to_string(loc.offset) + ": " +
                             (problem.empty() ? "not a vertex record" : problem));
  }
  std::string bad = invalid_content(record.vertex());
  auto lm = bad.empty() ? landmarks_from(record.vertex(), bad) : nullptr;
  if (!lm) {
    throw std::runtime_error(path + " at byte " + std::to_string(loc.offset) + ": " + bad);
  }
  return lm;
}

std::size_t MemoryManager::keep_only(const std::set<uint64_t>& wanted,
                                     const MapDurability* durable) {
  std::size_t loaded = 0;
  for (auto it = resident_.begin(); it != resident_.end();) {
    if (wanted.count(*it) == 0 && graph_.has_vertex(*it)) {
      Vertex& vertex = graph_.vertex(*it);
      // Evicted only once its record is durable: written to the page cache is not enough, since
      // a failed fdatasync means the record may never reach the disk, and then the RAM copy is
      // the only one. Records of earlier segments (closed, or loaded from disk) are durable.
      const RecordLocation& at = vertex.location;
      const bool on_disk =
          at.valid && (durable == nullptr || at.segment < durable->segment ||
                       (at.segment == durable->segment && at.offset < durable->bytes));
      if (on_disk) {
        vertex.landmarks.reset();
        it = resident_.erase(it);
        continue;
      }
    }
    ++it;
  }
  for (uint64_t id : wanted) {
    if (!graph_.has_vertex(id)) {
      continue;
    }
    Vertex& vertex = graph_.vertex(id);
    if (!vertex.landmarks && vertex.location.valid) {
      try {
        vertex.landmarks = MapStore::load_landmarks(dir_, vertex.location);
        ++loaded;
      } catch (const std::exception& e) {
        problems_.push_back("vertex " + std::to_string(id) + ": " + e.what());
        vertex.location.valid = false;  // never retried, never rewritten
      }
    }
    if (vertex.landmarks) {
      resident_.insert(id);
    }
  }
  return loaded;
}

}  // namespace homeward::perception
