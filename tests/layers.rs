//! The layering of ARCHITECTURE.md: no import cycle between the library's
//! top-level modules, and neither engine imports the dispatcher or the other
//! engine (checked by `scripts/module_graph.py`, which reads `crate::` paths).

#[test]
fn modules_import_one_way() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = std::process::Command::new("python3")
        .arg(root.join("scripts/module_graph.py"))
        .output()
        .expect("python3 runs scripts/module_graph.py");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "import cycles or layering breaks:\n{text}");
    assert!(text.contains("no cycles") && text.contains("wavefront  ->"), "{text}");
}
