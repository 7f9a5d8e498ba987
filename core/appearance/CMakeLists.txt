# owned by the appearance work; targets: loopmap_appearance
