-- 0003_edge_information: an edge's stated information matrix.
--
-- GraphEdge::information: the full 3x3 information of the measurement in its
-- own frame when its source stated one (a robot's odometry or loop
-- covariance, an imported file), as g2o's upper triangle (xx, xy, xt, yy, yt,
-- tt) in a 48-byte blob of 6 little-endian IEEE doubles. NULL: the edge's
-- variance and theta_sigma are its information, as before this migration.
--
-- Applied by storage/sqlite/schema_migrator.cc inside one transaction, which
-- also sets PRAGMA user_version = 3. Existing rows keep NULL.

ALTER TABLE edges ADD COLUMN information BLOB
  CHECK (information IS NULL OR length(information) = 48);
