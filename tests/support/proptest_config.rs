//! proptest settings shared by the random call sequences: `PROPTEST_CASES`
//! cases (default `cases`) and a fixed seed, so that CI runs the same cases
//! every time, unless `PROPTEST_RNG_SEED` says otherwise (`random` for soak
//! runs). Included by path into each test crate.

pub(crate) fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    use proptest::test_runner::{Config, RngSeed};
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(cases);
    let rng_seed = match std::env::var("PROPTEST_RNG_SEED") {
        Ok(v) if v == "random" => RngSeed::Random,
        Ok(v) => v
            .parse()
            .map(RngSeed::Fixed)
            .unwrap_or(RngSeed::Fixed(2026)),
        Err(_) => RngSeed::Fixed(2026),
    };
    Config {
        cases,
        rng_seed,
        failure_persistence: None,
        ..Config::default()
    }
}
