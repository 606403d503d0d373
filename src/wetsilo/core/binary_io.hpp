// Bit-exact binary (de)serialisation for checkpoints: fixed-width integers
// and IEEE doubles copied byte for byte (memcpy, host byte order), vectors
// with a 64-bit length prefix. A Reader that runs out of bytes or meets an
// implausible length throws std::runtime_error: a truncated or foreign file
// is rejected, never half-loaded.
#pragma once

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace wetsilo {

class BinaryWriter {
 public:
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put(const T& v) {
    const auto* b = reinterpret_cast<const char*>(&v);
    buf_.append(b, sizeof(T));
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void put_vector(const std::vector<T>& v) {
    put<std::uint64_t>(v.size());
    if (!v.empty()) buf_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  void put_string(std::string_view s) {
    put<std::uint64_t>(s.size());
    buf_.append(s.data(), s.size());
  }
  [[nodiscard]] const std::string& bytes() const { return buf_; }
  [[nodiscard]] std::string take() { return std::move(buf_); }

 private:
  std::string buf_;
};

class BinaryReader {
 public:
  explicit BinaryReader(std::string_view bytes) : data_(bytes) {}

  template <class T>
    requires std::is_trivially_copyable_v<T>
  T get() {
    T v{};
    get(v);
    return v;
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void get(T& v) {
    need(sizeof(T));
    std::memcpy(static_cast<void*>(&v), data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
  }
  template <class T>
    requires std::is_trivially_copyable_v<T>
  void get_vector(std::vector<T>& v) {
    const auto n = get<std::uint64_t>();
    if (n > (data_.size() - pos_) / sizeof(T)) throw std::runtime_error("checkpoint is truncated or corrupt");
    v.resize(static_cast<std::size_t>(n));
    if (n) std::memcpy(v.data(), data_.data() + pos_, static_cast<std::size_t>(n) * sizeof(T));
    pos_ += static_cast<std::size_t>(n) * sizeof(T);
  }
  std::string get_string() {
    const auto n = get<std::uint64_t>();
    need(n);
    std::string s(data_.substr(pos_, static_cast<std::size_t>(n)));
    pos_ += static_cast<std::size_t>(n);
    return s;
  }
  [[nodiscard]] bool at_end() const { return pos_ == data_.size(); }

 private:
  void need(std::uint64_t n) const {
    if (n > data_.size() - pos_) throw std::runtime_error("checkpoint is truncated or corrupt");
  }
  std::string_view data_;
  std::size_t pos_ = 0;
};

}  // namespace wetsilo
