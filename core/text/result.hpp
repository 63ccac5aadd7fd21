#pragma once
// The one result type of the non-real-time edges (configuration, fault specs, trace files, ...):
// a value, or an Error naming what was wrong and why. std::expected-like (C++20 has none); the
// real-time path keeps its status enums and never builds one (an Error holds strings).
#include <string>
#include <utility>
#include <variant>

namespace ns {

struct Error {
    std::string what; ///< the thing that was wrong: "fault 'frame-loss:150'", "line 12"
    std::string why;  ///< the reason: "loss (percent) '150' is out of range [0, 100]"
    /// "what: why" (either may be empty).
    std::string message() const
    {
        if (what.empty()) return why;
        if (why.empty()) return what;
        return what + ": " + why;
    }
};

template <class T> class [[nodiscard]] Result {
public:
    Result(T value) : v_(std::move(value)) {}
    Result(Error error) : v_(std::move(error)) {}

    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }
    /// The value; only when ok().
    T& value() & { return std::get<0>(v_); }
    const T& value() const& { return std::get<0>(v_); }
    T&& value() && { return std::get<0>(std::move(v_)); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    /// The error; only when !ok().
    const Error& error() const { return std::get<1>(v_); }

private:
    std::variant<T, Error> v_;
};

/// Success without a value, or an Error.
class [[nodiscard]] Status {
public:
    Status() = default;
    Status(Error error) : error_(std::move(error)), ok_(false) {}
    bool ok() const { return ok_; }
    explicit operator bool() const { return ok_; }
    const Error& error() const { return error_; }

private:
    Error error_;
    bool ok_ = true;
};

} // namespace ns
