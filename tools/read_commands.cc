// Read-only commands: map list, graph, versions, closures, closure show.
#include <algorithm>
#include <array>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "tools/commands.h"
#include "tools/json_convert.h"

namespace loopmap {
namespace {

// g2o's EDGE_SE2 information: the edge's stated one, else from loopmap's
// translation variance (metres) and heading sigma, isotropic in x, y.
void PrintG2o(const FullGraph& graph) {
  for (const v1::GraphNode& node : graph.nodes) {
    std::printf("VERTEX_SE2 %lld %.9g %.9g %.9g\n", static_cast<long long>(node.id()),
                node.pose().x(), node.pose().y(), node.pose().theta());
  }
  for (const v1::GraphEdge& edge : graph.edges) {
    const double v = std::max(edge.variance(), 1e-6);
    const double s = std::max(edge.theta_sigma(), 1e-6);
    std::array<double, 6> info = {1.0 / (v * v), 0.0, 0.0, 1.0 / (v * v), 0.0, 1.0 / (s * s)};
    if (edge.information_size() == 6) {
      std::copy(edge.information().begin(), edge.information().end(), info.begin());
    }
    std::printf("EDGE_SE2 %lld %lld %.9g %.9g %.9g %.17g %.17g %.17g %.17g %.17g %.17g\n",
                static_cast<long long>(edge.from()), static_cast<long long>(edge.to()),
                edge.measurement().x(), edge.measurement().y(), edge.measurement().theta(), info[0],
                info[1], info[2], info[3], info[4], info[5]);
  }
}

struct MapCreateFlags {
  std::string name;
  v1::LoopFramework framework = v1::LOOP_FRAMEWORK_UNSPECIFIED;
  bool json = false;
};

absl::Status RunMapCreate(MapClient& client, const MapCreateFlags& flags) {
  v1::MapOptions options;
  options.set_framework(flags.framework);
  LM_ASSIGN_OR_RETURN(v1::MapInfo map, client.CreateMap(flags.name, options));
  if (flags.json) {
    PrintJson(ToJson(map));
  } else {
    std::printf("created map \"%s\"\n", map.name().c_str());
  }
  return absl::OkStatus();
}

struct MapDeleteFlags {
  std::string name;
  bool yes = false;
  bool json = false;
};

absl::Status RunMapDelete(MapClient& client, const MapDeleteFlags& flags) {
  if (!flags.yes) {
    return absl::FailedPreconditionError(absl::StrFormat(
        "deleting map \"%s\" removes everything in it and cannot be undone: pass --yes",
        flags.name));
  }
  LM_ASSIGN_OR_RETURN(v1::DeleteMapResponse deleted, client.DeleteMap(flags.name));
  if (flags.json) {
    nlohmann::json out = ToJson(deleted.map());
    out["revoked_tokens"] =
        std::vector<std::string>(deleted.revoked_tokens().begin(), deleted.revoked_tokens().end());
    PrintJson(out);
    return absl::OkStatus();
  }
  std::printf("deleted map \"%s\": %lld nodes, %lld closures, head version %lld\n",
              deleted.map().name().c_str(), static_cast<long long>(deleted.map().node_count()),
              static_cast<long long>(deleted.map().closure_count()),
              static_cast<long long>(deleted.map().head_version()));
  for (const std::string& token : deleted.revoked_tokens()) {
    std::printf("revoked token \"%s\" (scoped to it)\n", token.c_str());
  }
  return absl::OkStatus();
}

struct MapListFlags {
  bool json = false;
};

absl::Status RunMapList(MapClient& client, const MapListFlags& flags) {
  LM_ASSIGN_OR_RETURN(std::vector<v1::MapInfo> maps, client.ListMaps());
  if (flags.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const v1::MapInfo& map : maps) out.push_back(ToJson(map));
    PrintJson(out);
    return absl::OkStatus();
  }
  std::printf("%-24s %8s %8s %8s\n", "NAME", "NODES", "VERSION", "CLOSURES");
  for (const v1::MapInfo& map : maps) {
    std::printf(
        "%-24s %8lld %8lld %8lld\n", map.name().c_str(), static_cast<long long>(map.node_count()),
        static_cast<long long>(map.head_version()), static_cast<long long>(map.closure_count()));
  }
  return absl::OkStatus();
}

struct GraphFlags {
  std::string map;
  int64_t version = 0;
  bool json = false;
  bool g2o = false;
};

absl::Status RunGraph(MapClient& client, const GraphFlags& flags) {
  const std::string& map = flags.map;
  LM_ASSIGN_OR_RETURN(FullGraph graph, client.GetGraph(map, flags.version));
  if (flags.g2o) {
    PrintG2o(graph);
  } else if (flags.json) {
    nlohmann::json nodes = nlohmann::json::array(), edges = nlohmann::json::array();
    for (const v1::GraphNode& node : graph.nodes) nodes.push_back(ToJson(node));
    for (const v1::GraphEdge& edge : graph.edges) edges.push_back(ToJson(edge));
    PrintJson({{"map", map}, {"version", graph.version}, {"nodes", nodes}, {"edges", edges}});
  } else {
    std::printf("map \"%s\" version %lld: %zu nodes, %zu edges\n", map.c_str(),
                static_cast<long long>(graph.version), graph.nodes.size(), graph.edges.size());
    for (const v1::GraphNode& node : graph.nodes) {
      std::printf("node %lld seq %lld  (%.3f, %.3f, %.3f)  variance %.3f\n",
                  static_cast<long long>(node.id()), static_cast<long long>(node.seq()),
                  node.pose().x(), node.pose().y(), node.pose().theta(), node.variance());
    }
  }
  return absl::OkStatus();
}

// versions and closures: one map, as text or JSON.
struct MapFlags {
  std::string map;
  bool json = false;
};

absl::Status RunVersions(MapClient& client, const MapFlags& flags) {
  LM_ASSIGN_OR_RETURN(std::vector<v1::VersionInfo> versions, client.ListVersions(flags.map));
  if (flags.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const v1::VersionInfo& version : versions) out.push_back(ToJson(version));
    PrintJson(out);
    return absl::OkStatus();
  }
  for (const v1::VersionInfo& version : versions) {
    const bool abandoned = version.state() == "abandoned";
    std::printf("%6lld <- %-6lld %-9s %s%s\n", static_cast<long long>(version.version()),
                static_cast<long long>(version.parent()), abandoned ? "abandoned" : "active",
                version.cause().c_str(),
                abandoned ? (" [abandoned: " + version.abandoned_reason() + "]").c_str() : "");
  }
  return absl::OkStatus();
}

absl::Status RunClosures(MapClient& client, const MapFlags& flags) {
  LM_ASSIGN_OR_RETURN(std::vector<v1::Closure> closures, client.ListClosures(flags.map));
  if (flags.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const v1::Closure& closure : closures) out.push_back(ToJson(closure));
    PrintJson(out);
    return absl::OkStatus();
  }
  std::printf("%4s %6s %8s %-9s %9s %7s %7s\n", "ID", "QUERY", "MATCHED", "STATE", "SCORE",
              "INLIERS", "DIST_M");
  for (const v1::Closure& closure : closures) {
    std::printf("%4lld %6lld %8lld %-9s %9.2f %7d %7.2f\n", static_cast<long long>(closure.id()),
                static_cast<long long>(closure.query_node()),
                static_cast<long long>(closure.matched_node()), StateName(closure.state()),
                closure.appearance_score(), closure.inliers(), closure.distance_m());
  }
  return absl::OkStatus();
}

struct ClosureShowFlags {
  std::string map;
  int64_t id = 0;
  bool json = false;
};

absl::Status RunClosureShow(MapClient& client, const ClosureShowFlags& flags) {
  LM_ASSIGN_OR_RETURN(v1::GetClosureResponse detail, client.GetClosure(flags.map, flags.id));
  if (flags.json) {
    nlohmann::json audit = nlohmann::json::array();
    for (const auto& record : detail.audit()) audit.push_back(ToJson(record));
    nlohmann::json transitions = nlohmann::json::array();
    for (const auto& t : detail.transitions()) {
      transitions.push_back({{"from", t.from() == v1::CLOSURE_STATE_UNSPECIFIED
                                          ? nullptr
                                          : nlohmann::json(StateName(t.from()))},
                             {"to", StateName(t.to())},
                             {"version", t.version()},
                             {"actor", t.actor()},
                             {"reason", t.reason()},
                             {"at_micros", t.at_micros()}});
    }
    PrintJson(
        {{"closure", ToJson(detail.closure())}, {"audit", audit}, {"transitions", transitions}});
    return absl::OkStatus();
  }
  const v1::Closure& c = detail.closure();
  std::printf("closure %lld: node %lld ~ node %lld, %s\n", static_cast<long long>(c.id()),
              static_cast<long long>(c.query_node()), static_cast<long long>(c.matched_node()),
              StateName(c.state()));
  std::printf("  appearance %.2f, %d matches, %d inliers, %.2f m from the estimate\n",
              c.appearance_score(), c.matches(), c.inliers(), c.distance_m());
  std::printf("  T_matched_query (%.3f, %.3f, %.3f) by %s\n  %s: %s\n", c.relative_pose().x(),
              c.relative_pose().y(), c.relative_pose().theta(), c.method().c_str(),
              c.detector().c_str(), c.reason().c_str());
  std::printf("  candidates considered for node %lld:\n", static_cast<long long>(c.query_node()));
  for (const auto& a : detail.audit()) {
    std::printf("    node %-6lld %-12s %-12s score %8.2f  %s\n",
                static_cast<long long>(a.candidate_node()), a.stage().c_str(), a.outcome().c_str(),
                a.appearance_score(), a.reason().c_str());
  }
  std::printf("  transitions:\n");
  for (const auto& t : detail.transitions()) {
    std::printf("    version %-6lld %-9s -> %-9s by %s: %s\n", static_cast<long long>(t.version()),
                t.from() == v1::CLOSURE_STATE_UNSPECIFIED ? "(created)" : StateName(t.from()),
                StateName(t.to()), t.actor().c_str(), t.reason().c_str());
  }
  return absl::OkStatus();
}

struct NavigationFlags {
  std::string map;
  std::string robot;
  bool json = false;
};

absl::Status RunNavigation(MapClient& client, const NavigationFlags& flags) {
  const std::string& robot = flags.robot;
  LM_ASSIGN_OR_RETURN(v1::NavigationTarget navigation,
                      client.GetNavigationTarget(flags.map, robot));
  nlohmann::json out = {{"mode", v1::NavigationMode_Name(navigation.mode())},
                        {"distance_since_closure_m", navigation.distance_since_closure_m()},
                        {"reason", navigation.reason()}};
  if (navigation.has_target()) {
    out["target_node"] = navigation.target_node();
    out["target_pose"] = ToJson(navigation.target_pose());
  }
  if (navigation.has_heading()) out["heading"] = navigation.heading();
  if (flags.json) {
    PrintJson(out);
  } else {
    std::printf("%s: mode %s, D_F %.1f m", robot.c_str(),
                v1::NavigationMode_Name(navigation.mode()).c_str(),
                navigation.distance_since_closure_m());
    if (navigation.has_target()) {
      std::printf(", target node %lld at (%.2f, %.2f)",
                  static_cast<long long>(navigation.target_node()), navigation.target_pose().x(),
                  navigation.target_pose().y());
    }
    if (navigation.has_heading()) std::printf(", heading %.2f rad", navigation.heading());
    std::printf(" (%s)\n", navigation.reason().c_str());
  }
  return absl::OkStatus();
}

}  // namespace

void AddMapCreateCommand(CLI::App& map, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapCreateFlags>();
  CLI::App* command = map.add_subcommand("create", "create an empty map");
  command->add_option("NAME", flags->name, "the new map's name")->required();
  AddChoice(*command, "--framework", flags->framework,
            {{"rank_based", v1::LOOP_FRAMEWORK_RANK_BASED}, {"bayes", v1::LOOP_FRAMEWORK_BAYES}},
            "loop-closure framework; when not given, the server's default");
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunMapCreate);
}

void AddMapDeleteCommand(CLI::App& map, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapDeleteFlags>();
  CLI::App* command = map.add_subcommand(
      "delete", "delete a map and everything in it, and revoke the tokens scoped to it (admin)");
  command->add_option("NAME", flags->name, "the map to delete")->required();
  command->add_flag("--yes", flags->yes, "yes, delete it: this cannot be undone");
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunMapDelete);
}

void AddMapListCommand(CLI::App& map, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapListFlags>();
  CLI::App* command = map.add_subcommand("list", "maps with node, version and closure counts");
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunMapList);
}

void AddGraphCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<GraphFlags>();
  CLI::App* command = parent.add_subcommand("graph", "a map's nodes and edges at one version");
  AddMapFlag(*command, flags->map);
  command->add_option("--version", flags->version, "map version; 0 = the head")
      ->check(AtLeast(0))
      ->capture_default_str();
  AddJsonFlag(*command, flags->json);
  command->add_flag("--g2o", flags->g2o, "print a g2o file (VERTEX_SE2, EDGE_SE2)");
  RunsOnline(*command, chosen, flags, &RunGraph);
}

void AddVersionsCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapFlags>();
  CLI::App* command = parent.add_subcommand("versions", "every version, active or abandoned");
  AddMapFlag(*command, flags->map);
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunVersions);
}

void AddClosuresCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapFlags>();
  CLI::App* command = parent.add_subcommand("closures", "a map's loop closures and their states");
  AddMapFlag(*command, flags->map);
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunClosures);
}

void AddClosureShowCommand(CLI::App& closure, ChosenCommand& chosen) {
  auto flags = std::make_shared<ClosureShowFlags>();
  CLI::App* command =
      closure.add_subcommand("show", "one closure and the candidates considered with it");
  AddMapFlag(*command, flags->map);
  command->add_option("ID", flags->id, "closure id")->required();
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunClosureShow);
}

void AddNavigationCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<NavigationFlags>();
  CLI::App* command = parent.add_subcommand("navigation", "where the robot should go next");
  AddMapFlag(*command, flags->map);
  command->add_option("--robot", flags->robot, "robot id")->required();
  AddJsonFlag(*command, flags->json);
  RunsOnline(*command, chosen, flags, &RunNavigation);
}

}  // namespace loopmap
