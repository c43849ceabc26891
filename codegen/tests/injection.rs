//! Strings from a robot file (and the label it is read under) cannot inject code into the
//! generated module: `name` and `source` are validated to safe characters, the header comment
//! escapes whatever it prints, and the exact strings travel as string-literal tokens.

use codegen::{Robot, RuntimeLocation, generate_module};

const UR5: &str = include_str!("../../robots/ur5.toml");

/// Strings that would end a comment, a string literal or an attribute if pasted raw, or that
/// hide text from a reader (bidirectional overrides).
const HOSTILE: &[&str] = &[
    "x\npub fn injected() -> u32 { 42 } //",
    "x\r\npub fn injected() -> u32 { 42 } //",
    "x\rpub fn injected() -> u32 { 42 } //",
    "nul\0byte",
    "*/ pub fn injected() -> u32 { 42 } /*",
    "\"; pub fn injected() -> u32 { 42 } const Y: &str = \"",
    "back\\slash\\n\\\"",
    "bidi \u{202E}dekcejni\u{202C} \u{2066}iso\u{2069} \u{200F}",
    "line\u{2028}separator\u{2029}",
    "tab\tand escape \u{1b}[31m",
];

fn with_name(name: &str) -> String {
    let start = UR5.find("\nname = ").expect("ur5.toml has a name") + 1;
    let end = start + UR5[start..].find('\n').expect("name line ends");
    let quoted = toml_basic_string(name);
    format!("{}name = {quoted}{}", &UR5[..start], &UR5[end..])
}

fn with_source(source: &str) -> String {
    let start = UR5.find("\nsource = ").expect("ur5.toml has a source") + 1;
    let end = start + UR5[start..].find('\n').expect("source line ends");
    let quoted = toml_basic_string(source);
    format!("{}source = {quoted}{}", &UR5[..start], &UR5[end..])
}

/// A TOML basic string holding `s` exactly (TOML escapes control characters as \uXXXX).
fn toml_basic_string(s: &str) -> String {
    let mut out = String::from('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Item names of a generated module, in order: fns, consts, traits by name, `impl`, `use`.
fn items(source: &str) -> (Vec<String>, syn::File) {
    let file = syn::parse_file(source).expect("generated source parses as a Rust file");
    let names = file
        .items
        .iter()
        .map(|item| match item {
            syn::Item::Fn(f) => format!("fn {}", f.sig.ident),
            syn::Item::Const(c) => format!("const {}", c.ident),
            syn::Item::Trait(t) => format!("trait {}", t.ident),
            syn::Item::Impl(_) => "impl".to_string(),
            syn::Item::Use(_) => "use".to_string(),
            other => format!("other {}", quote::ToTokens::to_token_stream(other)),
        })
        .collect();
    (names, file)
}

fn string_const(file: &syn::File, name: &str) -> String {
    for item in &file.items {
        if let syn::Item::Const(c) = item
            && c.ident == name
            && let syn::Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }) = &*c.expr
        {
            return s.value();
        }
    }
    panic!("no string constant {name}")
}

fn expected_items() -> Vec<String> {
    let robot = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    let module = generate_module(&robot, "robots/ur5.toml", UR5, RuntimeLocation::Inline)
        .expect("generates");
    items(&module.source).0
}

#[test]
fn robot_name_with_a_newline_is_rejected_naming_file_and_field() {
    for name in HOSTILE
        .iter()
        .filter(|s| s.chars().any(codegen::robot::is_unsafe_text_char))
    {
        let err = Robot::from_toml_str(&with_name(name), "evil.toml")
            .expect_err(&format!("name {name:?} must be rejected"))
            .to_string();
        assert!(err.starts_with("evil.toml: robot: field `name`"), "{err}");
        assert!(err.contains("not allowed"), "{err}");
        assert!(!err.contains('\n') && !err.contains('\0'), "{err:?}");
    }
    let err = Robot::from_toml_str(&with_name("   "), "blank.toml").expect_err("blank name");
    assert!(err.to_string().contains("field `name`"), "{err}");
}

#[test]
fn robot_source_with_a_newline_or_bidi_control_is_rejected() {
    for source in ["a\nb", "nul\0", "rtl \u{202E} override"] {
        let err = Robot::from_toml_str(&with_source(source), "evil.toml")
            .expect_err(&format!("source {source:?} must be rejected"))
            .to_string();
        assert!(err.starts_with("evil.toml: robot: field `source`"), "{err}");
    }
}

#[test]
fn robot_name_with_quotes_backslashes_and_comment_markers_round_trips() {
    let name = "UR5 \"quoted\" back\\slash */ /* // é ünïcødé";
    let text = with_name(name);
    let robot = Robot::from_toml_str(&text, "robots/ur5.toml").expect("printable name is fine");
    assert_eq!(robot.name, name);
    let module = generate_module(&robot, "robots/ur5.toml", &text, RuntimeLocation::Inline)
        .expect("generates");
    let (names, file) = items(&module.source);
    assert_eq!(names, expected_items());
    assert_eq!(string_const(&file, "NAME"), name);
    assert_eq!(string_const(&file, "ROBOT_TOML"), text);
}

#[test]
fn hostile_name_label_and_text_cannot_inject_items_into_the_generated_module() {
    // bypass validation (the fields are public): the emitter must be safe on its own
    let valid = Robot::from_toml_str(UR5, "robots/ur5.toml").expect("valid robot");
    let expected = expected_items();
    for hostile in HOSTILE {
        let mut robot = valid.clone();
        robot.name = hostile.to_string();
        let toml = format!("# {hostile}\n{UR5}");
        let module = generate_module(&robot, hostile, &toml, RuntimeLocation::Inline)
            .unwrap_or_else(|e| panic!("{hostile:?}: {e}"));
        let (names, file) = items(&module.source);
        assert_eq!(names, expected, "{hostile:?} changed the generated items");
        assert_eq!(string_const(&file, "NAME"), *hostile);
        assert_eq!(string_const(&file, "ROBOT_TOML"), toml);
        if let Some(c) = module
            .source
            .chars()
            .find(|&c| c != '\n' && codegen::robot::is_unsafe_text_char(c))
        {
            panic!("{hostile:?}: generated source contains U+{:04X}", c as u32);
        }
        let header: Vec<&str> = module.source.lines().take(4).collect();
        assert!(header.iter().all(|l| l.starts_with("// ")), "{header:#?}");
    }
}
