fn main() {
    cc::Build::new()
        .file("src/fmi/logger.c")
        .compile("vehsim_fmi2_logger");
    println!("cargo:rerun-if-changed=src/fmi/logger.c");
}
