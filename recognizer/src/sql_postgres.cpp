// The PostgreSQL adapter behind sql.h: the only file that includes libpq-fe.h.
//
// Connection: the URI as libpq reads it (postgresql://user@host:port/db?sslmode=...; the PG*
// environment variables fill what it leaves out, ~/.pgpass or PGPASSFILE holds the password:
// bisector never takes one on its command line and never prints one). A connect timeout and
// TCP keep-alives are set unless the URI sets its own, so a dead server is an error, not a
// hang. A connection found broken is re-established (once) at the start of the next
// transaction or statement outside one.
//
// Statements are always parameterised (PQexecParams): '?' becomes $1, $2, ...; byte arrays go
// as binary bytea, everything else as text that the server types from its context.
#include <libpq-fe.h>

#include <cmath>
#include <cstdio>
#include <cstring>

#include "sql.h"

namespace bisector::recognizer::sql {

namespace {

constexpr Oid kByteaOid = 17;

// '?' -> $n, outside quoted literals and identifiers.
std::string number_placeholders(std::string_view sql) {
  std::string out;
  out.reserve(sql.size() + 16);
  int n = 0;
  char quote = 0;
  for (char c : sql) {
    if (quote) {
      if (c == quote) quote = 0;
      out += c;
    } else if (c == '\'' || c == '"') {
      quote = c;
      out += c;
    } else if (c == '?') {
      out += '$' + std::to_string(++n);
    } else {
      out += c;
    }
  }
  return out;
}

std::string format_double(double d) {
  if (std::isnan(d)) return "NaN";
  if (std::isinf(d)) return d > 0 ? "Infinity" : "-Infinity";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", d);
  return buf;
}

class PgConnection final : public Connection {
 public:
  PgConnection(PGconn* c, std::string uri) : c_(c), name_(redact_uri(uri)) {}
  ~PgConnection() override { PQfinish(c_); }
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  Dialect dialect() const override { return Dialect::postgres; }
  const std::string& name() const override { return name_; }

  Result<Rows> query(std::string_view sql, const Params& params) override {
    if (auto s = ensure_connected(); !s.ok()) return s.error();
    const std::string text = number_placeholders(sql);
    std::vector<std::string> storage(params.size());
    std::vector<const char*> values(params.size(), nullptr);
    std::vector<int> lengths(params.size(), 0), formats(params.size(), 0);
    std::vector<Oid> types(params.size(), 0);
    for (size_t i = 0; i < params.size(); ++i) {
      const Value& v = params[i];
      if (const auto* x = std::get_if<int64_t>(&v)) {
        storage[i] = std::to_string(*x);
      } else if (const auto* d = std::get_if<double>(&v)) {
        storage[i] = format_double(*d);
      } else if (const auto* s = std::get_if<std::string>(&v)) {
        storage[i] = *s;
      } else if (const auto* b = std::get_if<Blob>(&v)) {
        values[i] = b->empty() ? "" : reinterpret_cast<const char*>(b->data());
        lengths[i] = static_cast<int>(b->size());
        formats[i] = 1;
        types[i] = kByteaOid;
        continue;
      } else {
        continue;  // NULL
      }
      values[i] = storage[i].c_str();
    }
    PGresult* r = PQexecParams(c_, text.c_str(), static_cast<int>(params.size()), types.data(),
                               values.data(), lengths.data(), formats.data(), 0);
    struct Clear {
      PGresult* r;
      ~Clear() { PQclear(r); }
    } clear{r};
    const auto st = PQresultStatus(r);
    if (st != PGRES_TUPLES_OK && st != PGRES_COMMAND_OK) return fail(r);
    retryable_ = false;
    Rows rows;
    const int nr = PQntuples(r), nc = PQnfields(r);
    rows.reserve(static_cast<size_t>(nr));
    for (int i = 0; i < nr; ++i) {
      std::vector<Value> row;
      row.reserve(static_cast<size_t>(nc));
      for (int c = 0; c < nc; ++c) {
        if (PQgetisnull(r, i, c)) {
          row.emplace_back(std::monostate{});
        } else if (PQftype(r, c) == kByteaOid) {
          size_t n = 0;
          unsigned char* p =
              PQunescapeBytea(reinterpret_cast<const unsigned char*>(PQgetvalue(r, i, c)), &n);
          if (!p) return Error{"out of memory decoding a bytea value", name_, {}, {}};
          row.emplace_back(Blob(p, p + n));
          PQfreemem(p);
        } else {
          row.emplace_back(std::string(PQgetvalue(r, i, c), static_cast<size_t>(PQgetlength(r, i, c))));
        }
      }
      rows.emplace_back(std::move(row));
    }
    return rows;
  }

  Status exec(std::string_view script) override {
    if (auto s = ensure_connected(); !s.ok()) return s;
    const std::string s(script);
    PGresult* r = PQexec(c_, s.c_str());
    const auto st = PQresultStatus(r);
    Status out;
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK)
      out = fail(r);
    else
      retryable_ = false;
    PQclear(r);
    return out;
  }

  Status begin(bool write) override {
    return exec(write ? "BEGIN ISOLATION LEVEL SERIALIZABLE" : "BEGIN");
  }
  Status commit() override { return exec("COMMIT"); }
  void rollback() override {
    if (PQstatus(c_) == CONNECTION_OK && PQtransactionStatus(c_) != PQTRANS_IDLE)
      PQclear(PQexec(c_, "ROLLBACK"));
  }
  bool last_error_retryable() const override { return retryable_; }

  Result<int> schema_version() override {
    auto t = query("SELECT to_regclass('meta') IS NOT NULL", {});
    if (!t.ok()) return t.error();
    if (t->empty() || (*t)[0].text(0) != "t") return 0;
    auto r = query("SELECT value FROM meta WHERE key = 'schema_version'", {});
    if (!r.ok()) return r.error();
    return r->empty() ? 0 : (*r)[0].i32(0);
  }
  Status set_schema_version(int v) override {
    auto r = query(
        "INSERT INTO meta(key, value) VALUES('schema_version', ?) "
        "ON CONFLICT(key) DO UPDATE SET value = excluded.value",
        {std::to_string(v)});
    if (!r.ok()) return r.error();
    return {};
  }
  Status lock_for_migration() override {
    // A transaction-scoped advisory lock: one migrating process at a time (the number is
    // bisector's own, "bisc" in ASCII).
    auto r = query("SELECT pg_advisory_xact_lock(1651077987)", {});
    if (!r.ok()) return r.error();
    return {};
  }
  Result<std::string> integrity_check() override {
    // PostgreSQL keeps its own consistency (WAL, checksums if enabled); what we can check is
    // that the server answers and our tables are there.
    auto r = query("SELECT COUNT(*) FROM clips", {});
    if (!r.ok()) return r.error();
    return std::string("ok");
  }
  Status ids_inserted(const std::string& table) override {
    const std::string sql = "SELECT setval(pg_get_serial_sequence('" + table +
                            "', 'id'), COALESCE((SELECT MAX(id) FROM " + table + "), 0) + 1, false)";
    auto r = query(sql, {});
    if (!r.ok()) return r.error();
    return {};
  }

 private:
  Status ensure_connected() {
    if (PQstatus(c_) == CONNECTION_OK) return {};
    PQreset(c_);
    if (PQstatus(c_) == CONNECTION_OK) return {};
    retryable_ = false;
    return Error{std::string("the server is unreachable: ") + PQerrorMessage(c_), name_, {}, {}};
  }
  Error fail(PGresult* r) {
    const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
    // 40001 serialization_failure, 40P01 deadlock_detected.
    retryable_ = state && (std::strcmp(state, "40001") == 0 || std::strcmp(state, "40P01") == 0);
    std::string msg = r ? PQresultErrorMessage(r) : "";
    if (msg.empty()) msg = PQerrorMessage(c_);
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    if (PQstatus(c_) != CONNECTION_OK) msg = "connection to the server lost: " + msg;
    return Error{msg, name_, {}, {}};
  }

  PGconn* c_;
  std::string name_;
  bool retryable_ = false;
};

}  // namespace

Result<std::unique_ptr<Connection>> open_postgres(const std::string& uri, bool read_only) {
  // Defaults first: the URI's own settings (expanded from "dbname") override them.
  const char* keys[] = {"connect_timeout", "keepalives",     "keepalives_idle",
                        "application_name", "dbname",        nullptr};
  const char* vals[] = {"10", "1", "10", "bisector", uri.c_str(), nullptr};
  PGconn* c = PQconnectdbParams(keys, vals, 1);
  auto conn = std::make_unique<PgConnection>(c, uri);
  if (!c) return Error{"cannot connect: out of memory", conn->name(), {}, {}};
  if (PQstatus(c) != CONNECTION_OK) {
    std::string msg = PQerrorMessage(c);
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == ' ')) msg.pop_back();
    return Error{"cannot connect to the server: " + msg, conn->name(), {}, {}};
  }
  // Quiet the server's NOTICEs ("relation already exists, skipping") on our stderr.
  PQsetNoticeProcessor(c, [](void*, const char*) {}, nullptr);
  if (read_only)
    if (auto s = conn->exec("SET default_transaction_read_only = on"); !s.ok()) return s.error();
  return std::unique_ptr<Connection>(std::move(conn));
}

}  // namespace bisector::recognizer::sql
