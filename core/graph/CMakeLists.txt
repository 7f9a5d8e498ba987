# owned by the graph work; targets: loopmap_graph
