-- 0001_initial: the first loopmap schema.
--
-- Versioned rows. Every row of the graph (nodes, node_poses, edges,
-- descriptors) carries the map version that wrote it. A row written at version
-- v is visible when reading version V if v <= V and v is not abandoned (rows of
-- abandoned versions stay visible only to readers of an abandoned version).
-- A node's pose at V is its latest visible node_poses row: one is written when
-- the node is created and one at each PoseUpdate. Nothing is ever deleted:
-- a rollback marks versions abandoned.
--
-- Audit rows (closures, closure_transitions, candidate_audit) and the input
-- journal are not versioned: they are the history itself.
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 1.

CREATE TABLE maps (
  map_id         INTEGER PRIMARY KEY,
  name           TEXT NOT NULL UNIQUE CHECK (name <> ''),
  created_micros INTEGER NOT NULL,
  options        TEXT NOT NULL DEFAULT ''
);

CREATE TABLE map_versions (
  map_id           INTEGER NOT NULL REFERENCES maps (map_id),
  version          INTEGER NOT NULL CHECK (version >= 0),
  parent           INTEGER,  -- NULL for a map's first version.
  cause            TEXT NOT NULL,
  created_micros   INTEGER NOT NULL,
  state            TEXT NOT NULL DEFAULT 'active' CHECK (state IN ('active', 'abandoned')),
  abandoned_reason TEXT,
  PRIMARY KEY (map_id, version)
) WITHOUT ROWID;

-- Every input as received with the exact ack it got. The rowid is the append
-- order, which is the replay order.
CREATE TABLE journal (
  journal_id INTEGER PRIMARY KEY,
  map_id     INTEGER NOT NULL REFERENCES maps (map_id),
  robot_id   TEXT NOT NULL,
  seq        INTEGER NOT NULL,
  stamp      REAL NOT NULL,
  input      BLOB NOT NULL,
  response   BLOB NOT NULL,
  UNIQUE (map_id, robot_id, seq)
);

-- A node id may appear once per branch of the version tree (a replay after a
-- rollback re-creates the same dense ids), hence created_version in the key.
CREATE TABLE nodes (
  map_id          INTEGER NOT NULL,
  node_id         INTEGER NOT NULL CHECK (node_id >= 0),
  created_version INTEGER NOT NULL,
  robot_id        TEXT NOT NULL,
  seq             INTEGER NOT NULL,
  stamp           REAL NOT NULL,
  odom_x          REAL NOT NULL,  -- Raw odometry T_odom_robot as sent.
  odom_y          REAL NOT NULL,
  odom_theta      REAL NOT NULL,
  PRIMARY KEY (map_id, node_id, created_version),
  FOREIGN KEY (map_id, created_version) REFERENCES map_versions (map_id, version)
) WITHOUT ROWID;

-- T_world_node and its variance (metres), one row per change.
CREATE TABLE node_poses (
  map_id   INTEGER NOT NULL,
  node_id  INTEGER NOT NULL,
  version  INTEGER NOT NULL,
  x        REAL NOT NULL,
  y        REAL NOT NULL,
  theta    REAL NOT NULL,
  variance REAL NOT NULL,
  PRIMARY KEY (map_id, node_id, version),
  FOREIGN KEY (map_id, version) REFERENCES map_versions (map_id, version)
) WITHOUT ROWID;

-- edge_id is assigned by the store, dense per map from 0, in commit order.
CREATE TABLE edges (
  map_id          INTEGER NOT NULL,
  edge_id         INTEGER NOT NULL CHECK (edge_id >= 0),
  from_node       INTEGER NOT NULL,
  to_node         INTEGER NOT NULL,
  kind            TEXT NOT NULL CHECK (kind IN ('odometry', 'loop')),
  x               REAL NOT NULL,  -- Measured T_from_to.
  y               REAL NOT NULL,
  theta           REAL NOT NULL,
  variance        REAL NOT NULL,
  theta_sigma     REAL NOT NULL,
  created_version INTEGER NOT NULL,
  PRIMARY KEY (map_id, edge_id),
  FOREIGN KEY (map_id, created_version) REFERENCES map_versions (map_id, version)
) WITHOUT ROWID;

CREATE TABLE descriptors (
  descriptor_id INTEGER PRIMARY KEY,
  map_id        INTEGER NOT NULL,
  node_id       INTEGER NOT NULL,
  version       INTEGER NOT NULL,  -- The version whose edit stored it.
  kind          TEXT NOT NULL,
  data          BLOB NOT NULL,
  FOREIGN KEY (map_id, version) REFERENCES map_versions (map_id, version)
);
CREATE INDEX descriptors_by_node ON descriptors (map_id, node_id);

-- Current state of each closure; its history is in closure_transitions.
CREATE TABLE closures (
  map_id           INTEGER NOT NULL,
  closure_id       INTEGER NOT NULL CHECK (closure_id >= 0),
  query_node       INTEGER NOT NULL,
  matched_node     INTEGER NOT NULL,
  state            TEXT NOT NULL
                   CHECK (state IN ('candidate', 'rejected', 'pending', 'accepted', 'revoked')),
  appearance_score REAL NOT NULL,
  distance_m       REAL NOT NULL,
  matches          INTEGER NOT NULL,
  inliers          INTEGER NOT NULL,
  t_x              REAL NOT NULL,  -- T_matched_query.
  t_y              REAL NOT NULL,
  t_theta          REAL NOT NULL,
  covariance       BLOB NOT NULL CHECK (length(covariance) = 72),  -- 9 little-endian doubles.
  method           TEXT NOT NULL,
  created_version  INTEGER NOT NULL,
  detector         TEXT NOT NULL,
  reason           TEXT NOT NULL,
  PRIMARY KEY (map_id, closure_id),
  FOREIGN KEY (map_id, created_version) REFERENCES map_versions (map_id, version)
) WITHOUT ROWID;
CREATE INDEX closures_by_query ON closures (map_id, query_node);

-- One row per state change of a closure, the first at its creation
-- (from_state NULL).
CREATE TABLE closure_transitions (
  transition_id INTEGER PRIMARY KEY,
  map_id        INTEGER NOT NULL,
  closure_id    INTEGER NOT NULL,
  from_state    TEXT,
  to_state      TEXT NOT NULL,
  version       INTEGER,  -- The version of the edit that made the change.
  actor         TEXT NOT NULL,  -- Detector, validator or operator id.
  reason        TEXT NOT NULL,
  at_micros     INTEGER NOT NULL,
  FOREIGN KEY (map_id, closure_id) REFERENCES closures (map_id, closure_id)
);
CREATE INDEX closure_transitions_by_closure ON closure_transitions (map_id, closure_id);

-- Every candidate the detector considered, with the thresholds in force.
CREATE TABLE candidate_audit (
  audit_id         INTEGER PRIMARY KEY,
  map_id           INTEGER NOT NULL REFERENCES maps (map_id),
  version          INTEGER,  -- The version of the edit that recorded it.
  query_node       INTEGER NOT NULL,
  candidate_node   INTEGER NOT NULL,
  stage            TEXT NOT NULL,
  outcome          TEXT NOT NULL,
  reason           TEXT NOT NULL,
  appearance_score REAL NOT NULL,
  distance_m       REAL NOT NULL,
  variance_m       REAL NOT NULL,
  matches          INTEGER NOT NULL,
  inliers          INTEGER NOT NULL,
  thresholds       TEXT NOT NULL,  -- JSON object.
  closure_id       INTEGER  -- NULL when the candidate made no closure.
);
CREATE INDEX candidate_audit_by_query ON candidate_audit (map_id, query_node);
