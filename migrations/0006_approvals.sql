-- 0006_approvals: operators' approvals of pending closures.
--
-- An approval accepts a pending closure without waiting for the robot to
-- validate it. Its state change is a closure_transitions row at the version
-- the approval made (a version with no node). The row here is how every
-- later replay knows the decision again: the input (robot_id, seq) that made
-- the closure is accepted at once when a replay closes it with matched_node.
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 6. Existing rows are kept as they are.

CREATE TABLE approvals (
  approval_id  INTEGER PRIMARY KEY,  -- Append order: oldest first.
  map_id       INTEGER NOT NULL REFERENCES maps (map_id),
  closure_id   INTEGER NOT NULL,
  robot_id     TEXT NOT NULL,
  seq          INTEGER NOT NULL,
  matched_node INTEGER NOT NULL,
  actor        TEXT NOT NULL,
  reason       TEXT NOT NULL,
  version      INTEGER NOT NULL,
  at_micros    INTEGER NOT NULL,
  FOREIGN KEY (map_id, version) REFERENCES map_versions (map_id, version)
);
CREATE INDEX approvals_by_map ON approvals (map_id);
