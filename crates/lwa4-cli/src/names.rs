//! Enum flags by their serde names: `--integrator rk4` and `--model full` parse exactly as
//! `"integrator": "rk4"` and `"model": "full"` do in a scenario file, so the command line
//! has no vocabulary of its own. [`parser`] turns `lwa4_ctrl::names` (the one place that
//! reads and writes enum names, for files, the CLI and Python alike) into a clap value
//! parser that lists the names in `--help` and in its error.

use clap::builder::{PossibleValuesParser, TypedValueParser};
use lwa4_ctrl::names;
use serde::de::DeserializeOwned;

/// A clap value parser for the unit enum `T` by its serde names.
pub fn parser<T: DeserializeOwned + Clone + Send + Sync + 'static>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(names::variants::<T>()).try_map(|name| names::parse::<T>("value", &name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{Arg, Command};
    use lwa4_ctrl::BiasModel;
    use lwa4_sim::IntegratorKind;

    fn cmd() -> Command {
        Command::new("t")
            .arg(Arg::new("integrator").long("integrator").value_parser(parser::<IntegratorKind>()))
            .arg(Arg::new("model").long("model").value_parser(parser::<BiasModel>()))
    }

    #[test]
    fn flags_parse_by_serde_name_and_list_them_on_error() {
        let m = cmd().try_get_matches_from(["t", "--integrator", "bs23", "--model", "full"]).unwrap();
        assert_eq!(m.get_one::<IntegratorKind>("integrator"), Some(&IntegratorKind::Bs23));
        assert_eq!(m.get_one::<BiasModel>("model"), Some(&BiasModel::Full));
        let e = cmd().try_get_matches_from(["t", "--integrator", "euler"]).unwrap_err().to_string();
        assert!(e.contains("rk3") && e.contains("rk4") && e.contains("bs23"), "{e}");
    }
}
