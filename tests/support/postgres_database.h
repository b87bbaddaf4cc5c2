// Test support: a fresh PostgreSQL database per test, on the server DLCC_TEST_POSTGRES_ADMIN_URL
// names (tests/services/postgres.sh starts one and writes that variable). Created on first use,
// dropped (with any connections still open) on destruction.
#pragma once

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <string>

#include <pqxx/pqxx>

namespace dlcc::testing_support {

class TemporaryPostgresDatabase {
 public:
  TemporaryPostgresDatabase() = default;
  ~TemporaryPostgresDatabase() {
    if (name_.empty()) return;
    try {
      pqxx::connection admin(AdminUrl());
      pqxx::nontransaction tx(admin);
      tx.exec("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    } catch (const std::exception&) {
      // The server is gone already; its folder goes with it.
    }
  }
  TemporaryPostgresDatabase(const TemporaryPostgresDatabase&) = delete;
  TemporaryPostgresDatabase& operator=(const TemporaryPostgresDatabase&) = delete;

  // The admin URL (postgresql://user@host:port/postgres), or null when no server is configured.
  static const char* AdminUrl() { return std::getenv("DLCC_TEST_POSTGRES_ADMIN_URL"); }

  // postgresql://user@host:port/<a new database>; throws when there is no server.
  const std::string& Url() {
    if (!url_.empty()) return url_;
    if (AdminUrl() == nullptr) throw std::runtime_error("DLCC_TEST_POSTGRES_ADMIN_URL is not set");
    static std::atomic<int> counter{0};
    name_ = "dlcc_test_" + std::to_string(getpid()) + "_" + std::to_string(++counter);
    {
      pqxx::connection admin(AdminUrl());
      pqxx::nontransaction tx(admin);
      tx.exec("CREATE DATABASE " + name_);
    }
    const std::string admin = AdminUrl();
    url_ = admin.substr(0, admin.rfind('/') + 1) + name_;
    return url_;
  }

 private:
  std::string name_, url_;
};

}  // namespace dlcc::testing_support
