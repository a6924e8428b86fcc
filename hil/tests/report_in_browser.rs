//! The report in a real browser: headless Chromium loads the `report.html`
//! of a short real run, and every figure must be drawn and the page's
//! console silent. The page is checked as the browser parsed it (its DOM
//! after load), so markup that a browser reads differently from the file
//! (an unclosed element swallowing a chart, say) fails here.
//!
//! Needs Debian's `chromium` (`ci/install.sh`); skipped loudly without it,
//! failed under `RIG_REQUIRE_TOOLS=1`.

mod common;
mod record_common;

use std::path::Path;
use std::process::Command;

use emergent_hil::cli::main_with;
use emergent_hil::exit;
use record_common::scratch;

const CHROMIUM: &str = "chromium";

/// A figure's data: a polyline of at least this many points (axes, ticks
/// and legend swatches are two-point polylines; a plotted series has
/// hundreds, the trajectory's slices a few each).
const DATA_POINTS: usize = 3;

fn chromium_or_skip(test: &str) -> bool {
    let found = Command::new(CHROMIUM)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        common::skip(test, "chromium is not installed (apt-get install chromium)");
    }
    found
}

/// Headless Chromium on `page` with `args`: its stdout and stderr. Each call
/// gets its own profile, so parallel tests do not share one.
fn chromium(page: &Path, args: &[&str]) -> (String, String) {
    let profile = page.with_extension("profile");
    let out = Command::new(CHROMIUM)
        .args(["--headless", "--no-sandbox", "--disable-gpu"])
        .args(["--enable-logging=stderr", "--v=0"])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(args)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium starts");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    assert!(out.status.success(), "chromium: {}", text(&out.stderr));
    (text(&out.stdout), text(&out.stderr))
}

/// The lines of Chromium's stderr that come from the page: its console
/// (`[pid:tid:time:INFO:CONSOLE:line] "message", source: url`, or
/// `CONSOLE(line)` in older builds) and a failed load. Chromium logs
/// `console.log` and `console.error` alike at INFO, so every console line
/// counts: the report has no scripts, so anything on its console is an
/// error or a warning about the page. All else is Chromium about itself
/// (D-Bus, GPU, VA-API, sandbox), noise even when tagged `ERROR:`.
fn page_messages(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|line| {
            let tag = line
                .strip_prefix('[')
                .and_then(|l| l.split_once(']'))
                .map_or("", |(tag, _)| tag);
            tag.contains(":CONSOLE")
                || line.contains("Uncaught")
                || line.contains("Page load failed")
        })
        .collect()
}

/// What is wrong with the loaded page `dom`, given its browser's `stderr`
/// and the number of figures the file has: console messages, a missing
/// figure, a figure without a caption or without data.
fn problems(dom: &str, stderr: &str, figures: usize) -> Vec<String> {
    let mut out: Vec<String> = page_messages(stderr)
        .into_iter()
        .map(|l| format!("console: {l}"))
        .collect();
    let svgs: Vec<&str> = dom
        .split("<svg")
        .skip(1)
        .map(|s| s.split("</svg>").next().unwrap_or(s))
        .collect();
    if svgs.len() != figures {
        out.push(format!(
            "{} figures in the DOM, {figures} in the file",
            svgs.len()
        ));
    }
    for (i, svg) in svgs.iter().enumerate() {
        let captioned = svg.split("<text").skip(1).any(|t| {
            let content = t.split_once('>').map_or("", |(_, c)| c);
            !content
                .split("</text>")
                .next()
                .unwrap_or("")
                .trim()
                .is_empty()
        });
        let data = svg.split("<polyline").skip(1).any(|p| {
            let points = p.split_once("points=\"").map_or("", |(_, v)| v);
            let points = points.split('"').next().unwrap_or("");
            points.split_whitespace().count() >= DATA_POINTS
        });
        if !captioned || !data {
            out.push(format!(
                "figure {i} is not drawn (text: {captioned}, data: {data})"
            ));
        }
    }
    out
}

#[test]
fn every_figure_of_a_real_report_is_drawn_and_its_console_is_silent() {
    if !chromium_or_skip("every_figure_of_a_real_report_is_drawn_and_its_console_is_silent") {
        return;
    }
    let dir = scratch("report-in-browser");
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/first-life.toml");
    let (scenario, out) = (scenario.display().to_string(), dir.display().to_string());
    let rig = [
        "rig",
        "run",
        &scenario,
        "--out",
        &out,
        "--duration-s",
        "30",
        "--quiet",
    ];
    assert_eq!(main_with(rig.into_iter().map(Into::into)), exit::SUCCESS);
    let page = dir.join("report.html");
    let html = std::fs::read_to_string(&page).expect("report.html written");
    let (dom, stderr) = chromium(&page, &["--dump-dom"]);
    let found = problems(&dom, &stderr, html.matches("<svg").count());
    assert!(found.is_empty(), "{found:#?}");
    assert!(html.matches("<svg").count() >= 6, "the map and five charts");
}

#[test]
fn the_check_fails_on_a_broken_page() {
    if !chromium_or_skip("the_check_fails_on_a_broken_page") {
        return;
    }
    let page = scratch("broken-page").join("broken.html");
    let drawn = "<svg><text>chart</text><polyline points=\"1,1 2,2 3,3 4,4 5,5 6,6 7,7 8,8 9,9 10,10\"/></svg>";
    let broken = format!("<html><body>{drawn}<svg/><script>this is not JS</script></body></html>");
    std::fs::write(&page, broken).expect("write");
    let (dom, stderr) = chromium(&page, &["--dump-dom"]);
    let found = problems(&dom, &stderr, 2);
    assert_eq!(found.len(), 2, "{found:#?}");
    assert!(found[0].contains("Uncaught SyntaxError"), "{found:#?}");
    assert!(found[1].starts_with("figure 1 is not drawn"), "{found:#?}");
}

/// Chromium's own complaints, copied from a run on Debian 12, are not the
/// page's.
#[test]
fn chromium_noise_is_not_a_page_message() {
    let stderr = "/usr/bin/chromium: 9: [: 25273532416: unexpected operator
[15817:15846:1224/105113.044542:ERROR:dbus/bus.cc:405] Failed to connect to the bus: Failed to connect to socket /run/dbus/system_bus_socket: No such file or directory
[15859:15859:1224/105113.180016:WARNING:media/gpu/vaapi/vaapi_wrapper.cc:1655] drmGetDevices2() has not found any devices
[15859:15859:1224/105113.247356:WARNING:sandbox/policy/linux/sandbox_linux.cc:405] InitializeSandbox() called with multiple threads in process gpu-process.
[15817:15817:1224/105113.697902:INFO:CONSOLE:2] \"an error here\", source: file:///tmp/cb/bad.html (2)
";
    assert_eq!(page_messages(stderr).len(), 1);
    assert!(page_messages(stderr)[0].contains("an error here"));
}
