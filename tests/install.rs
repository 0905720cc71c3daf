//! `tools/install.sh PREFIX` lays fluidrig out as a ROS 2 package (the ament index's
//! marker, share/fluidrig with package.xml, launch file, rviz view, params, scenes, URDFs,
//! DDS profile and interface sources, the node in lib/fluidrig), and ROS's own lookup
//! finds it there: ament_index_python (the PyPI wheel, in the ROS tests' venv) gives the
//! share folder and prefix, the installed launch file loads and defaults to the
//! installed files (tests/ros/check_install.py). `ros2 launch` itself needs a ROS
//! installation, which is not here.

mod common;
use common::{repo_path, repo_root, ros_venv, temp_dir};
use fluidrig::ros::args::params_file;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn install(prefix: &Path) -> Output {
    Command::new("bash")
        .arg(repo_path("tools/install.sh"))
        .arg("--binary")
        .arg(env!("CARGO_BIN_EXE_fluidrig"))
        .arg(prefix)
        .output()
        .expect("bash runs tools/install.sh")
}

fn log(out: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr))
}

/// Removes a test's folder (`temp_dir`), where the prefix was made.
fn clean(prefix: &Path) {
    let _ = std::fs::remove_dir_all(prefix.parent().expect("temp_dir/prefix"));
}

fn installed(tag: &str) -> PathBuf {
    let prefix = temp_dir(tag).join("prefix");
    let out = install(&prefix);
    assert!(out.status.success(), "tools/install.sh failed:\n{}", log(&out));
    prefix
}

#[test]
fn installed_package_is_found_through_the_ament_index() {
    let venv = ros_venv();
    let prefix = installed("ament");
    // From a folder outside the repository, as a user's shell would be.
    let out = Command::new(venv.join("bin/python"))
        .arg(repo_path("tests/ros/check_install.py"))
        .arg(&prefix)
        .arg(repo_root())
        .arg(env!("CARGO_PKG_VERSION"))
        .current_dir(&prefix)
        .env_remove("PYTHONPATH")
        .env("AMENT_PREFIX_PATH", &prefix)
        .output()
        .expect("the venv's python runs");
    let text = log(&out);
    assert!(out.status.success() && text.contains("check_install: all checks passed"), "{text}");
    clean(&prefix);
}

#[test]
fn installed_files_work_from_any_folder() {
    let prefix = installed("files");
    let share = prefix.join("share/fluidrig");
    assert!(prefix.join("share/ament_index/resource_index/packages/fluidrig").is_file());
    let exe = prefix.join("lib/fluidrig/fluidrig");
    assert_eq!(std::fs::read(&exe).expect("installed binary"), std::fs::read(env!("CARGO_BIN_EXE_fluidrig")).unwrap());
    assert!(prefix.join("bin/fluidrig").is_file(), "bin/fluidrig leads to the binary");
    // Every shipped scene, URDF, mesh and interface file is there, byte for byte.
    for (from, to) in [
        ("config/scenes", "config/scenes"),
        ("urdf", "urdf"),
        ("urdf/meshes", "urdf/meshes"),
        ("interfaces/simulation_interfaces", "interfaces/simulation_interfaces"),
        ("interfaces/simulation_interfaces/srv", "interfaces/simulation_interfaces/srv"),
        ("interfaces/simulation_interfaces/msg", "interfaces/simulation_interfaces/msg"),
        ("interfaces/simulation_interfaces/action", "interfaces/simulation_interfaces/action"),
    ] {
        let mut n = 0;
        for e in std::fs::read_dir(repo_path(from)).expect(from) {
            let p = e.unwrap().path();
            if p.is_file() {
                let name = p.file_name().unwrap();
                let got = std::fs::read(share.join(to).join(name)).unwrap_or_else(|e| panic!("{to}/{name:?}: {e}"));
                assert_eq!(got, std::fs::read(&p).unwrap(), "{to}/{name:?} as in the repository");
                n += 1;
            }
        }
        assert!(n > 0, "{from} has files");
    }
    // The installed params file names the installed default scene, so --params-file works
    // from anywhere.
    let params = params_file(&share.join("config/params/fluidrig.yaml"), "fluidrig", "/fluidrig").expect("parses");
    let scene = params.iter().find(|(n, _)| n == "scene").map(|(_, v)| v.clone()).expect("a scene parameter");
    let scene = match scene {
        fluidrig::params::ParamValue::String(s) => PathBuf::from(s),
        v => panic!("scene is {v:?}"),
    };
    assert_eq!(scene, share.join("config/scenes/dam_break_floating_body_dfsph.yaml"));
    // Installed scenes find their URDFs and meshes (relative to themselves) outside the
    // source tree.
    let elsewhere = temp_dir("files-cwd");
    for s in ["flap_gate", "dam_break_sculpture", "dam_break_floating_body_dfsph"] {
        let out = Command::new(&exe)
            .arg("check")
            .arg(share.join(format!("config/scenes/{s}.yaml")))
            .current_dir(&elsewhere)
            .env("FLUIDRIG_CACHE_DIR", elsewhere.join("cache"))
            .output()
            .expect("installed binary runs");
        assert!(out.status.success(), "installed {s}.yaml: {}", log(&out));
    }
    // local_setup.sh puts the prefix on AMENT_PREFIX_PATH and bin/ on PATH, once.
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            ". '{0}/local_setup.sh'; . '{0}/local_setup.sh'; echo \"$AMENT_PREFIX_PATH\"; command -v fluidrig",
            share.display()
        ))
        .env("AMENT_PREFIX_PATH", "/opt/ros/none")
        .output()
        .expect("sh runs");
    let want = format!("{}:/opt/ros/none\n{}\n", prefix.display(), prefix.join("bin/fluidrig").display());
    assert_eq!(String::from_utf8_lossy(&out.stdout), want);
    clean(&prefix);
    let _ = std::fs::remove_dir_all(&elsewhere);
}

#[test]
fn reinstall_replaces_and_foreign_folders_are_refused() {
    let prefix = installed("again");
    let share = prefix.join("share/fluidrig");
    std::fs::write(share.join("stale.txt"), "from an older install").unwrap();
    let out = install(&prefix);
    assert!(out.status.success(), "a second install: {}", log(&out));
    assert!(!share.join("stale.txt").exists(), "the share folder is laid anew");
    assert!(share.join("launch/fluidrig.launch.py").is_file());

    let foreign = temp_dir("foreign").join("prefix");
    std::fs::create_dir_all(foreign.join("share/fluidrig")).unwrap();
    std::fs::write(foreign.join("share/fluidrig/mine.txt"), "someone else's").unwrap();
    let out = install(&foreign);
    assert!(!out.status.success() && log(&out).contains("was not made by tools/install.sh"), "{}", log(&out));
    assert!(foreign.join("share/fluidrig/mine.txt").is_file(), "left alone");

    for bad in ["/", "/usr"] {
        let out = install(Path::new(bad));
        assert!(!out.status.success() && log(&out).contains("refusing PREFIX"), "{bad}: {}", log(&out));
    }
    let out = install(&repo_path("config/x"));
    assert!(!out.status.success() && log(&out).contains("inside the source tree"), "{}", log(&out));
    clean(&prefix);
    clean(&foreign);
}

#[test]
fn package_xml_is_the_crate_and_launch_file_in_both_layouts() {
    let xml = std::fs::read_to_string(repo_path("package.xml")).expect("package.xml at the repository root");
    assert!(xml.contains("<package format=\"3\">") && xml.contains("<name>fluidrig</name>"));
    assert!(
        xml.contains(&format!("<version>{}</version>", env!("CARGO_PKG_VERSION"))),
        "package.xml's version is the crate's"
    );
    // XML comments may not hold "--" (a parser refuses the file).
    for c in xml.split("<!--").skip(1) {
        let body = c.split("-->").next().unwrap();
        assert!(!body.contains("--"), "`--` in an XML comment of package.xml: {body}");
    }
    let launch = std::fs::read_to_string(repo_path("launch_scripts/fluidrig.launch.py")).unwrap();
    assert!(launch.contains("get_package_share_directory(PACKAGE)") && launch.contains("PACKAGE = \"fluidrig\""));
    for f in
        ["\"rviz\", \"fluidrig.rviz\"", "\"config\", \"fastdds_large_messages.xml\"", "\"lib\", PACKAGE, \"fluidrig\""]
    {
        assert!(launch.contains(f), "the installed layout names {f}");
    }
    let script = std::fs::read_to_string(repo_path("tools/install.sh")).unwrap();
    for f in ["rviz/fluidrig.rviz", "config/fastdds_large_messages.xml", "launch/fluidrig.launch.py"] {
        assert!(script.contains(f), "tools/install.sh installs {f}");
    }
}
