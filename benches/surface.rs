fn main() {} // placeholder until the surface benchmark lands
