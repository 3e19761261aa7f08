// Results of operations that read user input. An Error carries a message that already names the
// file and the place (line, JSON pointer, accessor index); the CLI prints it and exits with code 2.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

#include "vct/core/check.h"

namespace vct {

struct Error {
    std::string message;
};

template <typename T>
class [[nodiscard]] Result {
  public:
    Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design, like std::expected
    Result(Error error) : v_(std::move(error)) {}  // NOLINT

    bool ok() const { return v_.index() == 0; }
    explicit operator bool() const { return ok(); }

    T& value() & {
        VCT_CHECK(ok());
        return std::get<0>(v_);
    }
    T&& value() && {
        VCT_CHECK(ok());
        return std::get<0>(std::move(v_));
    }
    const T& value() const& {
        VCT_CHECK(ok());
        return std::get<0>(v_);
    }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    T& operator*() & { return value(); }
    const Error& error() const {
        VCT_CHECK(!ok());
        return std::get<1>(v_);
    }

  private:
    std::variant<T, Error> v_;
};

/// A Result for operations without a value.
struct Ok {};
using Status = Result<Ok>;

}  // namespace vct
