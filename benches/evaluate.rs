fn main() {} // placeholder until the evaluate benchmark lands
