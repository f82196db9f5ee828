fn main() {} // placeholder until the photometry benchmark lands
