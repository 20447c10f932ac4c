#include "scv/dds/csv.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace scv::dds {

void appendNumber(std::string& out, double v) {
  // One spelling per non-finite value, whatever its sign bit or payload.
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  if (std::isinf(v)) {
    out += v > 0 ? "inf" : "-inf";
    return;
  }
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
void appendNumber(std::string& out, long long v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
void appendNumber(std::string& out, unsigned long long v) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, r.ptr);
}
void appendText(std::string& out, std::string_view s) {
  if (s.find_first_of(",\"\n\r") == std::string_view::npos) {
    out += s;
    return;
  }
  out += '"';
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
}

namespace {
template <size_t N>
std::string_view view(const eprosima::fastrtps::fixed_string<N>& s) {
  return {s.c_str(), s.size()};
}
void header(std::string& o, const SampleHeader& h) {
  appendNumber(o, h.t_s());
  o += ',';
  appendNumber(o, static_cast<long long>(h.tick()));
  o += ',';
  appendNumber(o, static_cast<unsigned long long>(h.seq()));
  o += ',';
  appendText(o, view(h.source()));
}
void num(std::string& o, double v) {
  o += ',';
  appendNumber(o, v);
}
void inum(std::string& o, long long v) {
  o += ',';
  appendNumber(o, v);
}
void flag(std::string& o, bool b) { o += b ? ",1" : ",0"; }
template <size_t N>
void text(std::string& o, const eprosima::fastrtps::fixed_string<N>& s) {
  o += ',';
  appendText(o, view(s));
}
void text(std::string& o, const std::string& s) {
  o += ',';
  appendText(o, s);
}
}  // namespace

#define SCV_HDR(T, cols)       \
  template <>                  \
  const char* csvHeader<T>() { \
    return cols;               \
  }

SCV_HDR(PlantTruth, "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,planing_force_N,contact,h_prime,pi1,pi3")
SCV_HDR(SensorSample, "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,z_valid,w_valid,theta_valid,q_valid")
SCV_HDR(
    ControlCommand,
    "t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,status,iterations,cost_bound,deadline_missed")
SCV_HDR(ActuatorState,
        "t_s,tick,seq,source,delta_f_rad,delta_c_rad,fin_travel_sat,cav_travel_sat,fin_rate_sat,cav_rate_sat")
SCV_HDR(BenchClock, "t_s,tick,seq,source,dt_s,phase")
SCV_HDR(TickAck, "t_s,tick,seq,source,service")
SCV_HDR(TopicMark, "t_s,tick,seq,source,topic,published")
SCV_HDR(ServiceStatus, "t_s,tick,seq,source,service,state,ticks_done,deadline_misses,last_period_s,message")
SCV_HDR(BenchEvent, "t_s,tick,seq,source,severity,kind,text")
SCV_HDR(FaultCommand, "t_s,tick,seq,source,id,action,kind,target,start_s,duration_s,params")
#undef SCV_HDR

template <>
void csvRow(std::string& o, const PlantTruth& s) {
  header(o, s.header());
  num(o, s.z_m());
  num(o, s.w_mps());
  num(o, s.theta_rad());
  num(o, s.q_radps());
  num(o, s.planing_force_N());
  inum(o, s.contact());
  num(o, s.h_prime());
  num(o, s.pi1());
  num(o, s.pi3());
}
template <>
void csvRow(std::string& o, const SensorSample& s) {
  header(o, s.header());
  for (double v : s.value()) num(o, v);
  for (bool v : s.valid()) flag(o, v);
}
template <>
void csvRow(std::string& o, const ControlCommand& s) {
  header(o, s.header());
  inum(o, s.step());
  flag(o, s.computed());
  num(o, s.delta_f_rad());
  num(o, s.delta_c_rad());
  num(o, s.z_ref_m());
  inum(o, s.status());
  inum(o, s.iterations());
  num(o, s.cost_bound());
  flag(o, s.deadline_missed());
}
template <>
void csvRow(std::string& o, const ActuatorState& s) {
  header(o, s.header());
  num(o, s.delta_f_rad());
  num(o, s.delta_c_rad());
  for (bool v : s.travel_saturated()) flag(o, v);
  for (bool v : s.rate_saturated()) flag(o, v);
}
template <>
void csvRow(std::string& o, const BenchClock& s) {
  header(o, s.header());
  num(o, s.dt_s());
  inum(o, s.phase());
}
template <>
void csvRow(std::string& o, const TickAck& s) {
  header(o, s.header());
  text(o, s.service());
}
template <>
void csvRow(std::string& o, const TopicMark& s) {
  header(o, s.header());
  text(o, s.topic());
  inum(o, static_cast<long long>(s.published()));
}
template <>
void csvRow(std::string& o, const ServiceStatus& s) {
  header(o, s.header());
  text(o, s.service());
  inum(o, s.state());
  inum(o, static_cast<long long>(s.ticks_done()));
  inum(o, static_cast<long long>(s.deadline_misses()));
  num(o, s.last_period_s());
  text(o, s.message());
}
template <>
void csvRow(std::string& o, const BenchEvent& s) {
  header(o, s.header());
  inum(o, s.severity());
  text(o, s.kind());
  text(o, s.text());
}
template <>
void csvRow(std::string& o, const FaultCommand& s) {
  header(o, s.header());
  text(o, s.id());
  inum(o, s.action());
  text(o, s.kind());
  text(o, s.target());
  num(o, s.start_s());
  num(o, s.duration_s());
  std::string params;
  for (const auto& kv : s.params()) {
    if (!params.empty()) params += ';';
    params += std::string(view(kv.key())) + "=" + std::string(view(kv.value()));
  }
  text(o, params);
}

const char* timingCsvHeader() { return "t_s,step,solve_time_ms"; }
void timingCsvRow(std::string& o, const ControlCommand& c) {
  appendNumber(o, c.header().t_s());
  inum(o, c.step());
  num(o, c.solve_time_ms());
}

CsvFile::CsvFile(const std::string& path, const std::string& header, std::chrono::milliseconds flush_interval)
    : file_(path, flush_interval) {
  if (file_.writeLine(header)) file_.flush();
}
bool CsvFile::writeLine(const std::string& line) { return file_.writeLine(line); }
bool CsvFile::flush() { return file_.flush(); }
bool CsvFile::flushIfDue() { return file_.flushIfDue(); }
bool CsvFile::close() { return file_.close(); }
uint64_t CsvFile::lines() const {
  const uint64_t n = file_.lines();
  return n > 0 ? n - 1 : 0;
}

}  // namespace scv::dds
