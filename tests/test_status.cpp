#include <catch2/catch.hpp>

#include <memory>

#include "nmc/format.h"

using namespace nmc;

namespace {
StatusOr<int> parse_positive(int x) {
  if (x <= 0) return NMC_FAILURE(kInvalidArgument, "not positive: %d", x);
  return x;
}
Status twice(int x, int* out) {
  NMC_ASSIGN_OR_RETURN(int v, parse_positive(x));
  *out = 2 * v;
  return Status::ok();
}
}  // namespace

TEST_CASE("Status carries code and message through the macros", "[status]") {
  int out = 0;
  Status ok = twice(21, &out);
  CHECK(ok.is_ok());
  CHECK(out == 42);
  Status bad = twice(-3, &out);
  CHECK_FALSE(bad.is_ok());
  CHECK(bad.code() == StatusCode::kInvalidArgument);
  CHECK(bad.to_string().find("not positive: -3") != std::string::npos);
  CHECK(bad.to_string().rfind("invalid argument: ", 0) == 0);
}

TEST_CASE("StatusOr holds types without a default constructor", "[status]") {
  struct NoDefault {
    explicit NoDefault(int v) : value(v) {}
    int value;
  };
  StatusOr<NoDefault> a(NoDefault(5));
  REQUIRE(a.is_ok());
  CHECK(a->value == 5);
  StatusOr<NoDefault> b(Status(StatusCode::kCorrupt, "x"));
  CHECK_FALSE(b.is_ok());
  CHECK(b.status().code() == StatusCode::kCorrupt);
  StatusOr<std::unique_ptr<int>> c(std::make_unique<int>(7));
  std::unique_ptr<int> moved = std::move(c).value();
  CHECK(*moved == 7);
}
