ilbert: 1
task: keys
{name: a}: 1
