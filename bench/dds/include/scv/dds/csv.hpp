#pragma once
// One CSV file per topic. The header names every column with its unit (t_s, z_m, ...); numbers
// are written in the shortest form that reads back to the same double (std::to_chars), so a
// recording can be compared bit for bit and re-read without loss.
//
// Wall-clock quantities (ControlCommand.solve_time_ms) are kept out of the topic files: a
// lockstep recording is then byte-identical from run to run. They go to timing.csv instead.
#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "scv/common/line_file.hpp"
#include "scv/dds/topics.hpp"

namespace scv::dds {

// Appends the shortest round-trip text of v ("nan", "inf", "-inf" for non-finite values).
void appendNumber(std::string& out, double v);
void appendNumber(std::string& out, long long v);
void appendNumber(std::string& out, unsigned long long v);
// Quotes a text field if it holds a comma, quote or newline (RFC 4180).
void appendText(std::string& out, std::string_view s);

// Column header (no trailing newline) and one row for each recorded topic type.
template <class T>
const char* csvHeader();
template <class T>
void csvRow(std::string& out, const T& s);

template <>
const char* csvHeader<PlantTruth>();
template <>
const char* csvHeader<SensorSample>();
template <>
const char* csvHeader<ControlCommand>();
template <>
const char* csvHeader<ActuatorState>();
template <>
const char* csvHeader<BenchClock>();
template <>
const char* csvHeader<TickAck>();
template <>
const char* csvHeader<TopicMark>();
template <>
const char* csvHeader<ServiceStatus>();
template <>
const char* csvHeader<BenchEvent>();
template <>
const char* csvHeader<FaultCommand>();
template <>
void csvRow(std::string&, const PlantTruth&);
template <>
void csvRow(std::string&, const SensorSample&);
template <>
void csvRow(std::string&, const ControlCommand&);
template <>
void csvRow(std::string&, const ActuatorState&);
template <>
void csvRow(std::string&, const BenchClock&);
template <>
void csvRow(std::string&, const TickAck&);
template <>
void csvRow(std::string&, const TopicMark&);
template <>
void csvRow(std::string&, const ServiceStatus&);
template <>
void csvRow(std::string&, const BenchEvent&);
template <>
void csvRow(std::string&, const FaultCommand&);

// timing.csv: the wall-clock part of each control command.
const char* timingCsvHeader();
void timingCsvRow(std::string& out, const ControlCommand& c);

// A CSV file written line by line from any thread (scv::common::LineFile: whole lines, buffered
// for at most `flush_interval`, every write checked; on the first error the file ends on its last
// whole line and error() names it), so that a run that ends abnormally still leaves what it recorded
// up to (at most) that interval on disk. The header is written at once.
class CsvFile {
 public:
  // Throws std::runtime_error if the file cannot be created; a header that cannot be written is
  // the file's first error.
  CsvFile(const std::string& path, const std::string& header,
          std::chrono::milliseconds flush_interval = std::chrono::milliseconds(200));
  CsvFile(const CsvFile&) = delete;
  CsvFile& operator=(const CsvFile&) = delete;
  bool writeLine(const std::string& line);  // line without trailing newline; false once failed
  bool flush();
  bool flushIfDue();  // flush if the oldest buffered line is flush_interval old
  bool close();
  std::string error() const { return file_.error(); }  // "" or "<path>: <reason>"
  uint64_t lines() const;                              // data rows (the header not counted)
  const std::string& path() const { return file_.path(); }

 private:
  scv::common::LineFile file_;
};

}  // namespace scv::dds
