// The one seam between the interaction database's logic (database.cpp) and the SQL engines
// under it: a connection that runs parameterised statements and transactions. Two adapters
// implement it, each the only file that includes its library: sql_sqlite.cpp (sqlite3.h) and
// sql_postgres.cpp (libpq-fe.h). Internal to recognizer/: not installed.
//
// Statements use '?' placeholders in both dialects (the PostgreSQL adapter numbers them
// $1, $2, ...); values are always bound, never spliced into the text.
#pragma once

#include <bisector/result.h>

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace bisector::recognizer::sql {

using Blob = std::vector<uint8_t>;
/// A bound parameter or a column value. NULL is std::monostate.
using Value = std::variant<std::monostate, int64_t, double, std::string, Blob>;
using Params = std::vector<Value>;

/// One result row. Accessors convert between the numeric and text forms (PostgreSQL's text
/// results arrive as strings); a NULL reads as 0 / "" / empty.
class Row {
 public:
  explicit Row(std::vector<Value> v) : v_(std::move(v)) {}
  size_t size() const { return v_.size(); }
  bool null(size_t c) const { return std::holds_alternative<std::monostate>(v_.at(c)); }
  int64_t i64(size_t c) const;
  int i32(size_t c) const { return static_cast<int>(i64(c)); }
  double f64(size_t c) const;
  std::string text(size_t c) const;
  const Blob& blob(size_t c) const;

 private:
  std::vector<Value> v_;
};
using Rows = std::vector<Row>;

enum class Dialect { sqlite, postgres };

class Connection {
 public:
  virtual ~Connection() = default;
  virtual Dialect dialect() const = 0;
  /// What errors name: the file path, or the URI without its password.
  virtual const std::string& name() const = 0;
  /// Runs one statement with its parameters and returns every row it produced.
  virtual Result<Rows> query(std::string_view sql, const Params& params = {}) = 0;
  /// Runs a script of several statements without parameters (schema migrations).
  virtual Status exec(std::string_view script) = 0;
  /// Starts a transaction. write: one that will write (SQLite takes the write lock at once,
  /// BEGIN IMMEDIATE; PostgreSQL runs it SERIALIZABLE, so concurrent writers either commit
  /// as if one after the other or fail with a retryable serialization error).
  virtual Status begin(bool write) = 0;
  virtual Status commit() = 0;
  virtual void rollback() = 0;
  /// Whether the last failure was one that running the transaction again can cure
  /// (PostgreSQL serialization failure or deadlock; SQLite busy past its timeout).
  virtual bool last_error_retryable() const = 0;
  /// The schema version the database records (0: none yet).
  virtual Result<int> schema_version() = 0;
  /// Inside the migration transaction: records `v` (SQLite also in PRAGMA user_version).
  virtual Status set_schema_version(int v) = 0;
  /// Takes the lock that serialises migrations between processes (inside a transaction).
  virtual Status lock_for_migration() = 0;
  /// "ok", or the engine's integrity report.
  virtual Result<std::string> integrity_check() = 0;
  /// After rows were inserted with explicit ids (a copy): the next generated id follows them.
  virtual Status ids_inserted(const std::string& table) = 0;
};

/// True for "postgresql://..." and "postgres://..." (an empty rest means: all from the PG*
/// environment variables).
bool is_postgres_uri(std::string_view target);
/// The URI with any password (user:PASSWORD@, password=...) replaced by "***".
std::string redact_uri(std::string_view uri);

/// SQLite file (created if missing unless read_only).
Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, bool read_only);
/// PostgreSQL server by URI; read_only sets default_transaction_read_only.
Result<std::unique_ptr<Connection>> open_postgres(const std::string& uri, bool read_only);

}  // namespace bisector::recognizer::sql
