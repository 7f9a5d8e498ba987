# owned by the detection work; targets: loopmap_detection
