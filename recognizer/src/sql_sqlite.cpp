// The SQLite adapter behind sql.h: the only file that includes sqlite3.h. A file in WAL mode
// (one writer and any number of readers in other processes), foreign keys on, a 10 s busy
// timeout; the schema version lives in PRAGMA user_version (and meta.schema_version).
#include <sqlite3.h>

#include <string>

#include "sql.h"

namespace bisector::recognizer::sql {

namespace {

class SqliteConnection final : public Connection {
 public:
  SqliteConnection(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  ~SqliteConnection() override { sqlite3_close_v2(db_); }
  SqliteConnection(const SqliteConnection&) = delete;
  SqliteConnection& operator=(const SqliteConnection&) = delete;

  Dialect dialect() const override { return Dialect::sqlite; }
  const std::string& name() const override { return path_; }

  Result<Rows> query(std::string_view sql, const Params& params) override {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &st, nullptr) !=
        SQLITE_OK)
      return fail();
    struct Finalize {
      sqlite3_stmt* s;
      ~Finalize() { sqlite3_finalize(s); }
    } fin{st};
    for (size_t i = 0; i < params.size(); ++i) bind(st, static_cast<int>(i + 1), params[i]);
    Rows rows;
    int rc;
    while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
      const int n = sqlite3_column_count(st);
      std::vector<Value> row;
      row.reserve(n);
      for (int c = 0; c < n; ++c) row.push_back(column(st, c));
      rows.emplace_back(std::move(row));
    }
    if (rc != SQLITE_DONE) return fail(rc);
    retryable_ = false;
    return rows;
  }

  Status exec(std::string_view script) override {
    char* msg = nullptr;
    const std::string s(script);
    const int rc = sqlite3_exec(db_, s.c_str(), nullptr, nullptr, &msg);
    if (rc != SQLITE_OK) {
      Error e{std::string(msg ? msg : sqlite3_errstr(rc)), path_, {}, {}};
      sqlite3_free(msg);
      retryable_ = rc == SQLITE_BUSY || rc == SQLITE_LOCKED;
      return e;
    }
    return {};
  }

  Status begin(bool write) override { return exec(write ? "BEGIN IMMEDIATE" : "BEGIN"); }
  Status commit() override { return exec("COMMIT"); }
  void rollback() override {
    if (!sqlite3_get_autocommit(db_)) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  bool last_error_retryable() const override { return retryable_; }

  Result<int> schema_version() override {
    auto r = query("PRAGMA user_version", {});
    if (!r.ok()) return r.error();
    return r->empty() ? 0 : (*r)[0].i32(0);
  }
  Status set_schema_version(int v) override {
    if (auto s = exec("PRAGMA user_version=" + std::to_string(v)); !s.ok()) return s;
    auto r = query(
        "INSERT INTO meta(key, value) VALUES('schema_version', ?) "
        "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
        {std::to_string(v)});
    if (!r.ok()) return r.error();
    return {};
  }
  Status lock_for_migration() override { return {}; }  // BEGIN IMMEDIATE holds the write lock

  Result<std::string> integrity_check() override {
    auto r = query("PRAGMA integrity_check", {});
    if (!r.ok()) return r.error();
    std::string out;
    for (const auto& row : *r) out += (out.empty() ? "" : "\n") + row.text(0);
    return out;
  }
  Status ids_inserted(const std::string&) override { return {}; }  // rowids follow max(id)

  /// Whether the file holds a bisector schema at all (for a clear error on foreign files).
  bool has_clips_table() {
    auto r = query("SELECT COUNT(*) FROM sqlite_master WHERE type='table' AND name='clips'", {});
    return r.ok() && !r->empty() && (*r)[0].i64(0) > 0;
  }

 private:
  static void bind(sqlite3_stmt* st, int i, const Value& v) {
    if (const auto* x = std::get_if<int64_t>(&v)) {
      sqlite3_bind_int64(st, i, *x);
    } else if (const auto* d = std::get_if<double>(&v)) {
      sqlite3_bind_double(st, i, *d);
    } else if (const auto* s = std::get_if<std::string>(&v)) {
      sqlite3_bind_text(st, i, s->data(), static_cast<int>(s->size()), SQLITE_TRANSIENT);
    } else if (const auto* b = std::get_if<Blob>(&v)) {
      sqlite3_bind_blob(st, i, b->empty() ? "" : static_cast<const void*>(b->data()),
                        static_cast<int>(b->size()), SQLITE_TRANSIENT);
    } else {
      sqlite3_bind_null(st, i);
    }
  }
  static Value column(sqlite3_stmt* st, int c) {
    switch (sqlite3_column_type(st, c)) {
      case SQLITE_INTEGER:
        return static_cast<int64_t>(sqlite3_column_int64(st, c));
      case SQLITE_FLOAT:
        return sqlite3_column_double(st, c);
      case SQLITE_TEXT: {
        const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st, c));
        return std::string(p, static_cast<size_t>(sqlite3_column_bytes(st, c)));
      }
      case SQLITE_BLOB: {
        const auto* p = static_cast<const uint8_t*>(sqlite3_column_blob(st, c));
        return Blob(p, p + sqlite3_column_bytes(st, c));
      }
      default:
        return std::monostate{};
    }
  }
  Error fail(int rc = SQLITE_ERROR) {
    const int code = rc == SQLITE_ERROR ? sqlite3_errcode(db_) : rc;
    retryable_ = code == SQLITE_BUSY || code == SQLITE_LOCKED;
    return Error{sqlite3_errmsg(db_), path_, {}, {}};
  }

  sqlite3* db_;
  std::string path_;
  bool retryable_ = false;
};

}  // namespace

Result<std::unique_ptr<Connection>> open_sqlite(const std::string& path, bool read_only) {
  sqlite3* h = nullptr;
  const int flags = read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  const int rc = sqlite3_open_v2(path.c_str(), &h, flags, nullptr);
  auto conn = std::make_unique<SqliteConnection>(h, path);
  if (rc != SQLITE_OK)
    return Error{std::string("cannot open the database: ") + (h ? sqlite3_errmsg(h) : "out of memory"),
                 path, {}, {}};
  sqlite3_busy_timeout(h, 10000);
  // A file that only looks like SQLite fails on the first read ("file is not a database",
  // "database disk image is malformed"): say so plainly.
  const auto first = read_only ? conn->query("PRAGMA user_version", {}).ok()
                               : conn->exec("PRAGMA journal_mode=WAL; PRAGMA synchronous=NORMAL; "
                                            "PRAGMA foreign_keys=ON;")
                                     .ok();
  if (!first)
    return Error{std::string("not a usable SQLite database: ") + sqlite3_errmsg(h), path, {}, {}};
  if (read_only) {
    auto v = conn->schema_version();
    if (v.ok() && *v == 0)
      return Error{conn->has_clips_table()
                       ? "database without a schema version (damaged?)"
                       : "an SQLite database, but not an interaction database (no bisector "
                         "schema; `bisector index SESSIONS -o FILE` makes one)",
                   path, {}, {}};
  }
  return std::unique_ptr<Connection>(std::move(conn));
}

}  // namespace bisector::recognizer::sql
