-- 0005_tokens: the bearer tokens loopmapd accepts, each with a role and an
-- optional map scope (server/auth/access_policy.h).
--
-- Only the SHA-256 of a token's secret is stored (hex), so a copy of the
-- database does not let anyone in. name is what the audit records as the actor
-- of every decision made with the token. role is robot, operator or admin;
-- map_name NULL means every map. expires_micros and revoked_micros are NULL
-- while the token never expires / has not been revoked. Tokens span maps, so
-- they have no map_id: a scope names a map that may not exist yet.
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 5. A database migrated from version 4 has no
-- token; loopmapd with auth on then writes its first admin token beside it.

CREATE TABLE tokens (
  token_id       INTEGER PRIMARY KEY,
  name           TEXT NOT NULL UNIQUE CHECK (length(name) > 0),
  role           TEXT NOT NULL CHECK (role IN ('robot', 'operator', 'admin')),
  map_name       TEXT CHECK (map_name IS NULL OR length(map_name) > 0),
  secret_sha256  TEXT NOT NULL UNIQUE CHECK (length(secret_sha256) = 64),
  created_micros INTEGER NOT NULL,
  expires_micros INTEGER,
  revoked_micros INTEGER
);
