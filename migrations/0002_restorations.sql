-- 0002_restorations: restorations (paper §5.3) and the revocations they make.
--
-- A restoration abandons every version after restored_version (map_versions
-- state 'abandoned' with the restoration's reason), revokes closures and
-- replays the later inputs. Its revocations are closure_transitions rows
-- (to_state 'revoked' usually) linked by restoration_id; transitions made by
-- a keyframe edit (validation) have restoration_id NULL.
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 2. Existing rows are kept as they are.

CREATE TABLE restorations (
  restoration_id   INTEGER PRIMARY KEY,  -- Append order: oldest first.
  map_id           INTEGER NOT NULL REFERENCES maps (map_id),
  closure_id       INTEGER NOT NULL,  -- The invalidated closure.
  restored_version INTEGER NOT NULL,  -- The restoration point.
  forced_robot_id  TEXT NOT NULL,     -- The input forced to "no loop closure".
  forced_seq       INTEGER NOT NULL,
  actor            TEXT NOT NULL,
  reason           TEXT NOT NULL,
  replayed_inputs  INTEGER NOT NULL CHECK (replayed_inputs >= 0),
  new_head         INTEGER,  -- NULL when the restoration replayed nothing.
  at_micros        INTEGER NOT NULL,
  FOREIGN KEY (map_id, restored_version) REFERENCES map_versions (map_id, version)
);
CREATE INDEX restorations_by_map ON restorations (map_id);

-- The restoration that made the transition; NULL for edits' own transitions.
ALTER TABLE closure_transitions ADD COLUMN restoration_id INTEGER
  REFERENCES restorations (restoration_id);
CREATE INDEX closure_transitions_by_restoration ON closure_transitions (restoration_id);
