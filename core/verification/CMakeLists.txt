# owned by the verification work; targets: loopmap_verification
