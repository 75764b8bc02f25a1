// A controller's parameters by name: the tree experiments/compiled.py sends
// (`compiled.parameters`: each field its parameter class declares COMPILED, a nested parameter
// class as a section, a tuple of them as a list of sections), and the typed readers with which
// a gains struct reads each of its fields in the field's own declaration:
//
//   struct YangGains : Reads {
//     using Reads::Reads;
//     Vec surface_gain = diagonal("surface_gain", above_zero);    // λ, 1/s, p entries
//     double observer_time_constant = number("observer_time_constant", above_zero);  // T_Q, s
//   };
//
// read<YangGains>(reader) builds the struct, then refuses every name of its section that no
// field read: a parameter Python sends and C++ does not read is an error naming it, never
// dropped. So an option of a law is, in C++, its field's line here and its use in the law.
// Every number read is finite and within the range its field declares (the Range of the
// reader's call, as the Python class's annotation declares it: `Gain` > 0, `NonNegativeGain`
// >= 0, ...). Every error is a std::invalid_argument naming the parameter by its dotted path
// ("approach.surfaces[0].face", an entry as "c1[2]"). The tree is converted from Python once
// per loop, in module.cpp, bounded by the limits below.
#pragma once

#include <cmath>
#include <initializer_list>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "arm.hpp"

namespace hi {

// The bounds of a tree (module.cpp checks them while it converts one, before it holds more):
// sections and lists nested at most kMaxDepth levels (serialization.MAX_DEPTH of the Python
// side), at most kMaxValues values in all, at most kMaxEntries numbers in all its arrays, and
// names and texts of at most kMaxText characters.
constexpr int kMaxDepth = 32;
constexpr long kMaxValues = 10000;
constexpr long kMaxEntries = 1000000;
constexpr long kMaxText = 64;

struct Parameters;
using Section = std::shared_ptr<const Parameters>;

// One value: None, a number, a flag, a text, a vector, a matrix, a section, a list of sections.
using Parameter = std::variant<std::monostate, double, bool, std::string, Vec, Mat, Section,
                               std::vector<Section>>;

// What a value is, for the messages (in the order of Parameter's alternatives).
inline const char* kind_of(const Parameter& value) {
  static const char* const kinds[] = {"None",     "a number",  "a flag",    "a text",
                                      "a vector", "a matrix", "a section", "a list of sections"};
  return kinds[value.index()];
}

// A number as a message shows it (6 significant digits).
inline std::string number_text(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// A section of the tree: its path in the messages ("" at the top, "approach." inside the
// approach section) and its values by name.
struct Parameters {
  std::string path;
  std::map<std::string, Parameter> values;
};

// What a number read must be besides finite, as a message says it (`text`) and as a test
// (`holds`), declared by each field (the Python annotation's Check: a Gain above_zero, a
// NonNegativeGain at_least_zero).
struct Range {
  const char* text;
  bool (*holds)(double);
};
constexpr Range any_number{"", [](double) { return true; }};
constexpr Range above_zero{" and > 0", [](double x) { return x > 0.0; }};
constexpr Range at_least_zero{" and >= 0", [](double x) { return x >= 0.0; }};
constexpr Range zero_or_one{" and 0 or 1", [](double x) { return x == 0.0 || x == 1.0; }};
constexpr Range up_to_one{" and in (0, 1]", [](double x) { return x > 0.0 && x <= 1.0; }};
constexpr Range below_one{" and in (0, 1)", [](double x) { return x > 0.0 && x < 1.0; }};

// The sizes a gain is broadcast to and checked against, and the kind of task.
struct Shape {
  int p = 0, n = 0, nq = 0;  // task dimension, joint velocities, joint positions
  bool joint_task = false;   // the joint task (p = n = nq); else an end-effector task
};

// The reading of one section: each value taken by name, and every name given that was not
// taken refused by finish().
class Reader {
 public:
  // `who`: what reads the tree, for the message of a name it does not read
  // ("controller 'yang'").
  Reader(const Parameters& section, Shape shape, std::string who)
      : section_(section), shape_(shape), who_(std::move(who)) {}

  const Shape& shape() const { return shape_; }
  const std::string& who() const { return who_; }

  // The parameter `name` quoted by its path, for a message.
  std::string quoted(const std::string& name) const {
    return "parameter '" + section_.path + name + "'";
  }

  // The value of `name`, taken; an error if it was not given.
  const Parameter& take(const std::string& name) const {
    const auto found = section_.values.find(name);
    if (found == section_.values.end()) throw std::invalid_argument("no " + quoted(name));
    taken_.insert(name);
    return found->second;
  }

  // Every name of the section taken, else an error naming the first that was not.
  void finish() const {
    for (const auto& given : section_.values)
      if (taken_.count(given.first) == 0)
        throw std::invalid_argument(quoted(given.first) + " is not one " + who_ + " reads");
  }

 private:
  const Parameters& section_;
  Shape shape_;
  std::string who_;
  mutable std::set<std::string> taken_;
};

// The struct T read from `reader`'s section: every name of it must be read.
template <typename T, typename... Extra>
T read(const Reader& reader, Extra&&... extra) {
  T out(reader, std::forward<Extra>(extra)...);
  reader.finish();
  return out;
}

// The base of a struct read from a section, field by field in each field's declaration (see
// the top of this file). The reader is the struct's while it is built only: afterwards the
// struct holds plain values (and a pointer it never follows again).
class Reads {
 public:
  explicit Reads(const Reader& reader) : reader_(&reader) {}

 protected:
  const Reader& reader() const { return *reader_; }
  int p() const { return reader_->shape().p; }
  int n() const { return reader_->shape().n; }
  int nq() const { return reader_->shape().nq; }
  bool joint_task() const { return reader_->shape().joint_task; }

  void require(bool ok, const std::string& message) const {
    if (!ok) throw std::invalid_argument(message);
  }

  // A diagonal gain of `size` entries (p if not given), each finite and within `range`: a
  // number is broadcast, a vector of `size` entries taken as it is (as Python's as_vector).
  Vec diagonal(const std::string& name, Range range, long size = -1) const {
    if (size < 0) size = p();
    const Parameter& value = reader_->take(name);
    if (const double* number = std::get_if<double>(&value)) {
      check(name, *number, range);
      return Vec::Constant(size, *number);
    }
    const Vec* vector = std::get_if<Vec>(&value);
    require(vector != nullptr, reader_->quoted(name) + " must be a number or a vector, got " +
                                   kind_of(value));
    require(vector->size() == size, reader_->quoted(name) + " must be a number or have " +
                                        std::to_string(size) + " entries, got " +
                                        std::to_string(vector->size()));
    check_entries(name, *vector, range);
    return *vector;
  }

  // One number, finite and within `range`.
  double number(const std::string& name, Range range) const {
    const Parameter& value = reader_->take(name);
    const double* number = std::get_if<double>(&value);
    require(number != nullptr,
            reader_->quoted(name) + " must be a number, got " + kind_of(value));
    check(name, *number, range);
    return *number;
  }

  // One number, finite and within `range`, or None.
  std::optional<double> optional_number(const std::string& name, Range range) const {
    if (std::holds_alternative<std::monostate>(reader_->take(name))) return std::nullopt;
    return number(name, range);
  }

  // True or false.
  bool flag(const std::string& name) const {
    const Parameter& value = reader_->take(name);
    const bool* flag = std::get_if<bool>(&value);
    require(flag != nullptr, reader_->quoted(name) + " must be a flag, got " + kind_of(value));
    return *flag;
  }

  // One of the texts of `choices`, as the value paired with it.
  template <typename T>
  T choice(const std::string& name,
           std::initializer_list<std::pair<const char*, T>> choices) const {
    const Parameter& value = reader_->take(name);
    const std::string* text = std::get_if<std::string>(&value);
    std::string names;
    for (const auto& c : choices) {
      if (text != nullptr && *text == c.first) return c.second;
      names += (names.empty() ? "" : ", ") + std::string(c.first);
    }
    throw std::invalid_argument(reader_->quoted(name) + " must be one of " + names + ", got " +
                                (text != nullptr ? "'" + *text + "'" : kind_of(value)));
  }

  // A vector of `size` finite entries, or None.
  std::optional<Vec> optional_vector(const std::string& name, long size) const {
    const Parameter& value = reader_->take(name);
    if (std::holds_alternative<std::monostate>(value)) return std::nullopt;
    const Vec* vector = std::get_if<Vec>(&value);
    require(vector != nullptr,
            reader_->quoted(name) + " must be a vector or None, got " + kind_of(value));
    require(vector->size() == size, reader_->quoted(name) + " must have " +
                                        std::to_string(size) + " entries, got " +
                                        std::to_string(vector->size()));
    check_entries(name, *vector, any_number);
    return *vector;
  }

  // A rows × cols matrix of finite entries, or None.
  std::optional<Mat> optional_matrix(const std::string& name, long rows, long cols) const {
    const Parameter& value = reader_->take(name);
    if (std::holds_alternative<std::monostate>(value)) return std::nullopt;
    const Mat* matrix = std::get_if<Mat>(&value);
    require(matrix != nullptr,
            reader_->quoted(name) + " must be a matrix or None, got " + kind_of(value));
    require(matrix->rows() == rows && matrix->cols() == cols,
            reader_->quoted(name) + " must be " + std::to_string(rows) + "×" +
                std::to_string(cols) + ", got " + std::to_string(matrix->rows()) + "×" +
                std::to_string(matrix->cols()));
    for (long i = 0; i < rows; ++i)
      for (long j = 0; j < cols; ++j)
        check(name + "[" + std::to_string(i) + "][" + std::to_string(j) + "]", (*matrix)(i, j),
              any_number);
    return *matrix;
  }

  // The struct T read from the section `name` (every name of it read).
  template <typename T>
  T section(const std::string& name) const {
    const Parameter& value = reader_->take(name);
    const Section* section = std::get_if<Section>(&value);
    require(section != nullptr,
            reader_->quoted(name) + " must be a section, got " + kind_of(value));
    return read<T>(Reader(**section, reader_->shape(), reader_->who()));
  }

  // The struct T read from the section `name`, or None.
  template <typename T>
  std::optional<T> optional_section(const std::string& name) const {
    if (std::holds_alternative<std::monostate>(reader_->take(name))) return std::nullopt;
    return section<T>(name);
  }

  // A struct T read from each section of the list `name`.
  template <typename T>
  std::vector<T> sections(const std::string& name) const {
    const Parameter& value = reader_->take(name);
    const auto* list = std::get_if<std::vector<Section>>(&value);
    require(list != nullptr,
            reader_->quoted(name) + " must be a list of sections, got " + kind_of(value));
    std::vector<T> out;
    for (const Section& item : *list)
      out.push_back(read<T>(Reader(*item, reader_->shape(), reader_->who())));
    return out;
  }

  // The struct T read from this same section (fields of one Python class that C++ groups,
  // such as the contact-aware options).
  template <typename T>
  T part() const {
    return T(*reader_);
  }

  // The same, kept if `keep`, else None (read, and so checked, either way: the posture gains
  // of a square task).
  template <typename T>
  std::optional<T> part_if(bool keep) const {
    T part(*reader_);
    if (keep) return part;
    return std::nullopt;
  }

 private:
  // The number `value` of the parameter `name` (or of its entry: "c1[2]") finite and within
  // `range`, else an error naming it.
  void check(const std::string& name, double value, Range range) const {
    require(std::isfinite(value) && range.holds(value),
            reader_->quoted(name) + " must be finite" + range.text + ", got " +
                number_text(value));
  }

  // Each entry of `vector` checked, named by its index.
  void check_entries(const std::string& name, const Vec& vector, Range range) const {
    for (long i = 0; i < vector.size(); ++i)
      check(name + "[" + std::to_string(i) + "]", vector(i), range);
  }

  const Reader* reader_;
};

}  // namespace hi
